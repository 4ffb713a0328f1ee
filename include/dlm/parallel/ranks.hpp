// The processes of a run (MPI ranks) as the rest of dlm sees them: no MPI
// types here, so code that never sends a message compiles without mpi.h.
// Without MPI (DLM_ENABLE_MPI=OFF), or before MPI is started, there is one
// rank and every call below is the identity.
#pragma once

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

namespace dlm {

// Starts MPI for the life of `dlm run` (MPI_Init / MPI_Finalize); a no-op
// without MPI.
class MpiSession {
public:
  MpiSession(int &argc, char **&argv);
  ~MpiSession();
  MpiSession(const MpiSession &) = delete;
  MpiSession &operator=(const MpiSession &) = delete;
};

bool mpi_enabled(); // built with MPI
int world_rank();
int world_size();

// Ends every rank at once after an error only this rank saw (no hang).
[[noreturn]] void abort_all_ranks(int status);

// Collectives over all ranks; each must be called by every rank.
void broadcast_bytes(std::vector<unsigned char> &bytes, int root);
void broadcast_string(std::string &s, int root);
double broadcast_double(double x, int root);
int max_over_ranks(int x);
// Every rank's x, in rank order (the same vector on every rank).
std::vector<double> gather_all(const std::vector<double> &x);
// Each rank's bytes at `root` (rank order); empty on the others.
std::vector<std::vector<unsigned char>> gather_bytes(const std::vector<unsigned char> &bytes,
                                                     int root);

// The members of a collective: the processes of the run (world_ranks()),
// or, in a test, threads standing in for them.
class RankGroup {
public:
  virtual ~RankGroup() = default;
  // Every member's bytes, in rank order, on every member (sizes may differ).
  virtual std::vector<std::vector<unsigned char>>
  share(const std::vector<unsigned char> &bytes) const = 0;
};
const RankGroup &world_ranks();
// share() of world_ranks().
std::vector<std::vector<unsigned char>> share_bytes(const std::vector<unsigned char> &bytes);
// The first non-empty message in rank order, on every member ("" if none):
// an error that some ranks saw becomes every rank's, so all can throw it.
std::string first_message(const std::string &mine, const RankGroup &group = world_ranks());
// Every member's doubles, in rank order, on every member (sizes may differ).
std::vector<std::vector<double>> share_doubles(const std::vector<double> &x,
                                               const RankGroup &group = world_ranks());

// The face exchange of a halo, in flight: post_faces sends `send_lo` to rank
// `lo` and `send_hi` to rank `hi` and receives what they send into `recv_lo`
// and `recv_hi` (a rank of -1 is no neighbour), with non-blocking sends and
// receives; wait() (or the destructor) waits for them. `channel` keeps
// exchanges apart (one per axis and field). The buffers must outlive it.
class PendingFaces {
public:
  PendingFaces();
  PendingFaces(PendingFaces &&) noexcept;
  PendingFaces &operator=(PendingFaces &&) noexcept;
  ~PendingFaces();
  void wait();

private:
  friend PendingFaces post_faces(int, int, int, const void *, const void *, void *, void *,
                                 std::size_t);
  struct Requests;
  std::unique_ptr<Requests> req_;
};
PendingFaces post_faces(int channel, int lo, int hi, const void *send_lo, const void *send_hi,
                        void *recv_lo, void *recv_hi, std::size_t bytes);

// The MPI library takes device (CUDA) pointers itself (Open MPI's
// MPIX_Query_cuda_support); otherwise faces are staged through host copies.
bool device_aware_mpi();

} // namespace dlm
