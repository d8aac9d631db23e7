#include "collide/pose.hpp"

#include <Eigen/Dense>
#include <charconv>
#include <cmath>

namespace collide {
namespace {

Eigen::Matrix3d to_eigen(const Mat3<double>& m) {
  Eigen::Matrix3d e;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) e(r, c) = m(r, c);
  return e;
}

// Poses read from text carry about 1e-7 relative error when written with 6 digits; a tighter
// tolerance would call most real-world rigid poses "sheared".
constexpr double kSimilarityTolerance = 1e-6;
// Below this ratio of singular values the map folds objects flat: their triangles would be
// degenerate and the inverse needed by the narrow phase meaningless.
constexpr double kSingularRatio = 1e-12;

}  // namespace

std::optional<Pose> make_pose(const double (&m)[16], std::string& why) {
  for (double v : m)
    if (!std::isfinite(v)) {
      why = "matrix has a NaN or Inf entry";
      return std::nullopt;
    }
  if (m[12] != 0 || m[13] != 0 || m[14] != 0 || m[15] != 1) {
    // Each entry as the shortest text that reads back the same double: 1.0000001 is not "1".
    auto text = [](double v) {
      char buffer[32];
      return std::string(buffer, std::to_chars(buffer, buffer + sizeof buffer, v).ptr);
    };
    why = "last row is " + text(m[12]) + ' ' + text(m[13]) + ' ' + text(m[14]) + ' ' + text(m[15]) +
          ", expected 0 0 0 1 (projective matrices are not poses)";
    return std::nullopt;
  }
  Pose pose;
  for (int r = 0; r < 3; ++r) {
    pose.affine.linear.row[r] = {m[4 * r], m[4 * r + 1], m[4 * r + 2]};
    pose.affine.translation[r] = m[4 * r + 3];
  }
  const Eigen::Matrix3d linear = to_eigen(pose.affine.linear);
  const Eigen::Matrix3d gram = linear.transpose() * linear;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(gram, Eigen::EigenvaluesOnly);
  const double smax = std::sqrt(std::max(eig.eigenvalues()(2), 0.0));
  const double smin = std::sqrt(std::max(eig.eigenvalues()(0), 0.0));
  if (!(smax > 0) || smin <= kSingularRatio * smax) {
    why = "linear part is singular (it flattens the object)";
    return std::nullopt;
  }
  pose.stretch = smax;
  const double scale2 = gram.trace() / 3;
  pose.similarity =
      ((gram - scale2 * Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() <= kSimilarityTolerance * scale2);
  pose.scale = pose.similarity ? std::sqrt(scale2) : 0;
  return pose;
}

Pose make_similarity_pose(const Mat3<double>& rotation, double scale, Vec3<double> translation) {
  Pose pose;
  pose.affine = {scale * rotation, translation};
  pose.similarity = true;
  pose.scale = scale;
  pose.stretch = scale;
  return pose;
}

void pose_matrix(const Pose& pose, double (&m)[16]) {
  for (int r = 0; r < 3; ++r) {
    m[4 * r] = pose.affine.linear(r, 0);
    m[4 * r + 1] = pose.affine.linear(r, 1);
    m[4 * r + 2] = pose.affine.linear(r, 2);
    m[4 * r + 3] = pose.affine.translation[r];
  }
  m[12] = m[13] = m[14] = 0;
  m[15] = 1;
}

}  // namespace collide
