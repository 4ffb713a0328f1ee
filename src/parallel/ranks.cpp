// Definitions of parallel/ranks.hpp: MPI where dlm is built with it
// (DLM_HAVE_MPI), one rank otherwise.
#include "dlm/parallel/ranks.hpp"

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <stdexcept>

#ifdef DLM_HAVE_MPI
// The C API only: Open MPI's and MPICH's mpi.h otherwise pull in their C++
// bindings, which need their own library.
#define OMPI_SKIP_MPICXX 1
#define MPICH_SKIP_MPICXX 1
#include <mpi.h>
#if __has_include(<mpi-ext.h>)
#include <mpi-ext.h> // MPIX_CUDA_AWARE_SUPPORT (Open MPI)
#endif
#endif

namespace dlm {

#ifdef DLM_HAVE_MPI

namespace {
bool started() {
  int init = 0, fin = 0;
  MPI_Initialized(&init);
  MPI_Finalized(&fin);
  return init && !fin;
}
void check(int rc, const char *what) {
  if (rc != MPI_SUCCESS)
    throw std::runtime_error(std::string("MPI: ") + what + " failed");
}
} // namespace

MpiSession::MpiSession(int &argc, char **&argv) {
  if (!started())
    MPI_Init(&argc, &argv);
}
MpiSession::~MpiSession() {
  if (started())
    MPI_Finalize();
}
bool mpi_enabled() { return true; }
int world_rank() {
  int r = 0;
  if (started())
    MPI_Comm_rank(MPI_COMM_WORLD, &r);
  return r;
}
int world_size() {
  int n = 1;
  if (started())
    MPI_Comm_size(MPI_COMM_WORLD, &n);
  return n;
}
void abort_all_ranks(int status) {
  if (started() && world_size() > 1)
    MPI_Abort(MPI_COMM_WORLD, status);
  std::exit(status);
}
void broadcast_bytes(std::vector<unsigned char> &bytes, int root) {
  if (world_size() == 1)
    return;
  unsigned long long n = bytes.size();
  check(MPI_Bcast(&n, 1, MPI_UNSIGNED_LONG_LONG, root, MPI_COMM_WORLD), "MPI_Bcast");
  bytes.resize(n);
  // In pieces under 2^31 bytes (MPI counts are int).
  const std::size_t piece = std::size_t(1) << 30;
  for (std::size_t o = 0; o < n; o += piece)
    check(MPI_Bcast(bytes.data() + o, int(std::min<std::size_t>(piece, n - o)), MPI_BYTE, root,
                    MPI_COMM_WORLD),
          "MPI_Bcast");
}
void broadcast_string(std::string &s, int root) {
  std::vector<unsigned char> b(s.begin(), s.end());
  broadcast_bytes(b, root);
  s.assign(b.begin(), b.end());
}
double broadcast_double(double x, int root) {
  if (world_size() > 1)
    check(MPI_Bcast(&x, 1, MPI_DOUBLE, root, MPI_COMM_WORLD), "MPI_Bcast");
  return x;
}
int max_over_ranks(int x) {
  int y = x;
  if (world_size() > 1)
    check(MPI_Allreduce(&x, &y, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD), "MPI_Allreduce");
  return y;
}
std::vector<double> gather_all(const std::vector<double> &x) {
  const int n = world_size();
  if (n == 1)
    return x;
  std::vector<double> all(x.size() * n);
  check(MPI_Allgather(x.data(), int(x.size()), MPI_DOUBLE, all.data(), int(x.size()), MPI_DOUBLE,
                      MPI_COMM_WORLD),
        "MPI_Allgather");
  return all;
}
std::vector<std::vector<unsigned char>> gather_bytes(const std::vector<unsigned char> &bytes,
                                                     int root) {
  const int n = world_size(), me = world_rank();
  std::vector<std::vector<unsigned char>> out;
  if (n == 1) {
    out.push_back(bytes);
    return out;
  }
  // Point to point, one rank at a time: no count limit, and root's memory
  // holds one message more than the result at most.
  const std::size_t piece = std::size_t(1) << 30;
  if (me == root) {
    out.resize(n);
    for (int r = 0; r < n; ++r) {
      if (r == root) {
        out[r] = bytes;
        continue;
      }
      unsigned long long len = 0;
      check(MPI_Recv(&len, 1, MPI_UNSIGNED_LONG_LONG, r, 900, MPI_COMM_WORLD, MPI_STATUS_IGNORE),
            "MPI_Recv");
      out[r].resize(len);
      for (std::size_t o = 0; o < len; o += piece)
        check(MPI_Recv(out[r].data() + o, int(std::min<std::size_t>(piece, len - o)), MPI_BYTE, r,
                       901, MPI_COMM_WORLD, MPI_STATUS_IGNORE),
              "MPI_Recv");
    }
  } else {
    unsigned long long len = bytes.size();
    check(MPI_Send(&len, 1, MPI_UNSIGNED_LONG_LONG, root, 900, MPI_COMM_WORLD), "MPI_Send");
    for (std::size_t o = 0; o < len; o += piece)
      check(MPI_Send(bytes.data() + o, int(std::min<std::size_t>(piece, len - o)), MPI_BYTE, root,
                     901, MPI_COMM_WORLD),
            "MPI_Send");
  }
  return out;
}
struct PendingFaces::Requests {
  MPI_Request req[4];
  int n = 0;
};
PendingFaces::PendingFaces() = default;
PendingFaces::PendingFaces(PendingFaces &&) noexcept = default;
PendingFaces &PendingFaces::operator=(PendingFaces &&o) noexcept {
  if (this != &o) {
    wait();
    req_ = std::move(o.req_);
  }
  return *this;
}
PendingFaces::~PendingFaces() {
  try {
    wait();
  } catch (...) {
  }
}
void PendingFaces::wait() {
  if (!req_)
    return;
  const auto r = std::move(req_);
  check(MPI_Waitall(r->n, r->req, MPI_STATUSES_IGNORE), "MPI_Waitall");
}
PendingFaces post_faces(int channel, int lo, int hi, const void *send_lo, const void *send_hi,
                        void *recv_lo, void *recv_hi, std::size_t bytes) {
  // Tag 10 + 2c: a message travelling towards -axis; 10 + 2c + 1: towards
  // +axis. With two ranks on a periodic axis lo == hi, and the tags tell the
  // two messages apart.
  PendingFaces p;
  p.req_ = std::make_unique<PendingFaces::Requests>();
  auto &q = *p.req_;
  const int count = int(bytes);
  if (std::size_t(count) != bytes)
    throw std::runtime_error("MPI: a halo face over 2 GiB (use more ranks)");
  const int down = 10 + 2 * channel, up = down + 1;
  if (lo >= 0)
    check(MPI_Irecv(recv_lo, count, MPI_BYTE, lo, up, MPI_COMM_WORLD, &q.req[q.n++]), "MPI_Irecv");
  if (hi >= 0)
    check(MPI_Irecv(recv_hi, count, MPI_BYTE, hi, down, MPI_COMM_WORLD, &q.req[q.n++]),
          "MPI_Irecv");
  if (lo >= 0)
    check(MPI_Isend(send_lo, count, MPI_BYTE, lo, down, MPI_COMM_WORLD, &q.req[q.n++]),
          "MPI_Isend");
  if (hi >= 0)
    check(MPI_Isend(send_hi, count, MPI_BYTE, hi, up, MPI_COMM_WORLD, &q.req[q.n++]), "MPI_Isend");
  return p;
}
bool device_aware_mpi() {
#if defined(MPIX_CUDA_AWARE_SUPPORT) && MPIX_CUDA_AWARE_SUPPORT
  return MPIX_Query_cuda_support() == 1;
#else
  return false;
#endif
}

#else // one rank

MpiSession::MpiSession(int &, char **&) {}
MpiSession::~MpiSession() {}
bool mpi_enabled() { return false; }
int world_rank() { return 0; }
int world_size() { return 1; }
void abort_all_ranks(int status) { std::exit(status); }
void broadcast_bytes(std::vector<unsigned char> &, int) {}
void broadcast_string(std::string &, int) {}
double broadcast_double(double x, int) { return x; }
int max_over_ranks(int x) { return x; }
std::vector<double> gather_all(const std::vector<double> &x) { return x; }
std::vector<std::vector<unsigned char>> gather_bytes(const std::vector<unsigned char> &bytes, int) {
  return {bytes};
}
struct PendingFaces::Requests {};
PendingFaces::PendingFaces() = default;
PendingFaces::PendingFaces(PendingFaces &&) noexcept = default;
PendingFaces &PendingFaces::operator=(PendingFaces &&) noexcept = default;
PendingFaces::~PendingFaces() = default;
void PendingFaces::wait() {}
PendingFaces post_faces(int, int, int, const void *, const void *, void *, void *, std::size_t) {
  throw std::logic_error("post_faces: dlm was built without MPI");
}
bool device_aware_mpi() { return false; }

#endif

// In terms of the collectives above, with or without MPI.
std::vector<std::vector<unsigned char>> share_bytes(const std::vector<unsigned char> &bytes) {
  if (world_size() == 1)
    return {bytes};
  const auto parts = gather_bytes(bytes, 0);
  // Rank 0 sends them all as one message: a length before each part.
  std::vector<unsigned char> all;
  for (const auto &p : parts) {
    const unsigned long long n = p.size();
    const auto *b = reinterpret_cast<const unsigned char *>(&n);
    all.insert(all.end(), b, b + sizeof n);
    all.insert(all.end(), p.begin(), p.end());
  }
  broadcast_bytes(all, 0);
  std::vector<std::vector<unsigned char>> out;
  for (std::size_t o = 0; o < all.size();) {
    unsigned long long n = 0;
    std::memcpy(&n, all.data() + o, sizeof n);
    o += sizeof n;
    out.emplace_back(all.begin() + std::ptrdiff_t(o), all.begin() + std::ptrdiff_t(o + n));
    o += n;
  }
  return out;
}

namespace {
struct WorldRanks final : RankGroup {
  std::vector<std::vector<unsigned char>>
  share(const std::vector<unsigned char> &bytes) const override {
    return share_bytes(bytes);
  }
};
} // namespace

const RankGroup &world_ranks() {
  static const WorldRanks w;
  return w;
}

std::vector<std::vector<double>> share_doubles(const std::vector<double> &x,
                                               const RankGroup &group) {
  const auto *b = reinterpret_cast<const unsigned char *>(x.data());
  std::vector<std::vector<double>> out;
  for (const auto &part :
       group.share(std::vector<unsigned char>(b, b + x.size() * sizeof(double)))) {
    out.emplace_back(part.size() / sizeof(double));
    std::memcpy(out.back().data(), part.data(), part.size());
  }
  return out;
}

std::string first_message(const std::string &mine, const RankGroup &group) {
  for (const auto &p : group.share(std::vector<unsigned char>(mine.begin(), mine.end())))
    if (!p.empty())
      return std::string(p.begin(), p.end());
  return "";
}

} // namespace dlm
