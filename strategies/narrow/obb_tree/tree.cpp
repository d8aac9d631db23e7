#include "strategies/narrow/obb_tree/tree.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <limits>
#include <numeric>

namespace collide {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;

Vector3d ev(Vec3<double> v) { return {v.x, v.y, v.z}; }

Vec3<double> centroid(const Triangle<double>& t) { return (1.0 / 3.0) * (t.v[0] + t.v[1] + t.v[2]); }

// Pads half extents by a few ulps of the box's coordinates: vertices projected with rounding
// must stay inside, so that the box test stays conservative against the triangle test.
template <class T>
Vec3<T> padded(Vec3<T> half, Vec3<T> center) {
  const T pad = T(8) * std::numeric_limits<T>::epsilon() * (max_abs(center) + max_component(half));
  return half + Vec3<T>{pad, pad, pad};
}

struct Fit {
  Matrix3d axes;  // columns, major first
  double split_value;
};

// Covariance of a triangle set from RAPID's triangle moments (area-weighted, so a finely tessellated
// region does not pull the axes); plain vertex covariance when the set has no area at all.
Fit fit_axes(const Mesh& mesh, const uint32_t* begin, const uint32_t* end) {
  double area_total = 0;
  Vector3d weighted_mean = Vector3d::Zero();
  Matrix3d second = Matrix3d::Zero();
  for (const uint32_t* it = begin; it != end; ++it) {
    const Triangle<double>& t = mesh[*it];
    const Vector3d p = ev(t.v[0]), q = ev(t.v[1]), r = ev(t.v[2]);
    const double area = 0.5 * (q - p).cross(r - p).norm();
    const Vector3d m = (p + q + r) / 3;
    area_total += area;
    weighted_mean += area * m;
    second += (area / 12) * (9 * m * m.transpose() + p * p.transpose() + q * q.transpose() + r * r.transpose());
  }
  Matrix3d covariance;
  Vector3d mean;
  if (area_total > 0) {
    mean = weighted_mean / area_total;
    covariance = second / area_total - mean * mean.transpose();
  } else {
    mean = Vector3d::Zero();
    second.setZero();
    const double count = 3.0 * double(end - begin);
    for (const uint32_t* it = begin; it != end; ++it)
      for (const auto& v : mesh[*it].v) mean += ev(v) / count;
    for (const uint32_t* it = begin; it != end; ++it)
      for (const auto& v : mesh[*it].v) second += (ev(v) - mean) * (ev(v) - mean).transpose() / count;
    covariance = second;
  }
  const Eigen::SelfAdjointEigenSolver<Matrix3d> eig(covariance);
  Fit fit;
  fit.axes.col(0) = eig.eigenvectors().col(2).normalized();
  fit.axes.col(1) = eig.eigenvectors().col(1).normalized();
  fit.axes.col(2) = fit.axes.col(0).cross(fit.axes.col(1)).normalized();  // right-handed
  fit.split_value = fit.axes.col(0).dot(mean);
  return fit;
}

Obb<double> fit_box(const Mesh& mesh, const uint32_t* begin, const uint32_t* end, const Matrix3d& axes) {
  Vector3d lo = Vector3d::Constant(std::numeric_limits<double>::infinity());
  Vector3d hi = -lo;
  for (const uint32_t* it = begin; it != end; ++it)
    for (const auto& v : mesh[*it].v) {
      const Vector3d local = axes.transpose() * ev(v);
      lo = lo.cwiseMin(local);
      hi = hi.cwiseMax(local);
    }
  const Vector3d center = axes * ((lo + hi) / 2);
  const Vector3d half = (hi - lo) / 2;
  Obb<double> box;
  for (int r = 0; r < 3; ++r) box.axes.row[r] = {axes(r, 0), axes(r, 1), axes(r, 2)};
  box.center = {center.x(), center.y(), center.z()};
  box.half = padded(Vec3<double>{half.x(), half.y(), half.z()}, box.center);
  return box;
}

}  // namespace

ObbTree<double> build_obb_tree(const Mesh& mesh, const ObbBuildOptions& options) {
  ObbTree<double> tree;
  if (mesh.empty()) return tree;
  const uint32_t leaf_size = std::max<uint32_t>(1, options.leaf_size);
  std::vector<uint32_t> order(mesh.size());
  std::iota(order.begin(), order.end(), 0u);

  struct Task {
    uint32_t node, begin, end, depth;
  };
  // An explicit stack: mean splits can be unbalanced, and a deep recursion would overflow.
  std::vector<Task> stack{{0, 0, uint32_t(mesh.size()), 1}};
  tree.nodes.emplace_back();
  while (!stack.empty()) {
    const Task task = stack.back();
    stack.pop_back();
    uint32_t* begin = order.data() + task.begin;
    uint32_t* end = order.data() + task.end;
    const Fit fit = fit_axes(mesh, begin, end);
    ObbNode<double>& node = tree.nodes[task.node];
    node.box = fit_box(mesh, begin, end, fit.axes);
    tree.depth = std::max<std::size_t>(tree.depth, task.depth);
    if (task.end - task.begin <= leaf_size) {
      node.first = task.begin;
      node.count = task.end - task.begin;
      continue;
    }
    const Vector3d major = fit.axes.col(0);
    auto projection = [&](uint32_t t) { return major.dot(ev(centroid(mesh[t]))); };
    uint32_t* middle = std::partition(begin, end, [&](uint32_t t) { return projection(t) < fit.split_value; });
    if (middle == begin || middle == end) {
      middle = begin + (end - begin) / 2;
      std::nth_element(begin, middle, end, [&](uint32_t a, uint32_t b) { return projection(a) < projection(b); });
    }
    const auto left = int32_t(tree.nodes.size());
    node.left = left;
    node.right = left + 1;
    tree.nodes.emplace_back();  // invalidates `node`
    tree.nodes.emplace_back();
    const auto split = uint32_t(middle - order.data());
    stack.push_back({uint32_t(left + 1), split, task.end, task.depth + 1});
    stack.push_back({uint32_t(left), task.begin, split, task.depth + 1});
  }
  tree.source_index = order;
  tree.triangles.reserve(order.size());
  for (uint32_t t : order) tree.triangles.push_back(mesh[t]);
  return tree;
}

template <class T>
ObbTree<T> convert_tree(const ObbTree<double>& tree) {
  if constexpr (std::is_same_v<T, double>) {
    return tree;
  } else {
    ObbTree<T> out;
    out.depth = tree.depth;
    out.source_index = tree.source_index;
    out.nodes.reserve(tree.nodes.size());
    for (const auto& n : tree.nodes) {
      ObbNode<T> m;
      m.box.axes = cast<T>(n.box.axes);
      m.box.center = cast<T>(n.box.center);
      m.box.half = padded(cast<T>(n.box.half), m.box.center);
      m.left = n.left;
      m.right = n.right;
      m.first = n.first;
      m.count = n.count;
      out.nodes.push_back(m);
    }
    out.triangles.reserve(tree.triangles.size());
    for (const auto& t : tree.triangles) out.triangles.push_back(cast<T>(t));
    return out;
  }
}

template ObbTree<float> convert_tree<float>(const ObbTree<double>&);
template ObbTree<double> convert_tree<double>(const ObbTree<double>&);

template <class T>
ObbForest<T> flatten(const std::vector<ObbTree<T>>& trees) {
  ObbForest<T> f;
  for (const ObbTree<T>& tree : trees) {
    const int32_t node_base = int32_t(f.axes.size());
    const uint32_t triangle_base = uint32_t(f.triangles.size());
    f.mesh_root.push_back(tree.nodes.empty() ? -1 : node_base);
    f.mesh_depth.push_back(tree.depth);
    f.mesh_first.push_back(triangle_base);
    f.mesh_count.push_back(uint32_t(tree.triangles.size()));
    for (const ObbNode<T>& n : tree.nodes) {
      f.axes.push_back(n.box.axes);
      f.center.push_back(n.box.center);
      f.half.push_back(n.box.half);
      f.left.push_back(n.leaf() ? -1 : node_base + n.left);
      f.right.push_back(n.leaf() ? -1 : node_base + n.right);
      f.first.push_back(triangle_base + n.first);
      f.count.push_back(n.count);
    }
    f.triangles.insert(f.triangles.end(), tree.triangles.begin(), tree.triangles.end());
  }
  return f;
}

template <class T>
ObbForest<T> build_forest(const std::vector<Mesh>& meshes, const ObbBuildOptions& options) {
  std::vector<ObbTree<T>> trees;
  trees.reserve(meshes.size());
  for (const Mesh& mesh : meshes) trees.push_back(convert_tree<T>(build_obb_tree(mesh, options)));
  return flatten(trees);
}

template ObbForest<float> flatten(const std::vector<ObbTree<float>>&);
template ObbForest<double> flatten(const std::vector<ObbTree<double>>&);
template ObbForest<float> build_forest<float>(const std::vector<Mesh>&, const ObbBuildOptions&);
template ObbForest<double> build_forest<double>(const std::vector<Mesh>&, const ObbBuildOptions&);

}  // namespace collide
