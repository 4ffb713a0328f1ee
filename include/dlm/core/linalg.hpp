// The small dense types of the host-side setup (double precision, Eigen).
#pragma once

#include <Eigen/Dense>

namespace dlm {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Vec6 = Eigen::Matrix<double, 6, 1>;
using Mat6 = Eigen::Matrix<double, 6, 6>;

} // namespace dlm
