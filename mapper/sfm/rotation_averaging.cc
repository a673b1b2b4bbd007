#include "mapper/sfm/rotation_averaging.h"

#include <algorithm>
#include <cmath>

#include "colmap_ext/geometry/pose.h"
#include "colmap_ext/util/option_check.h"

namespace deepaat {
namespace {

// Rotations by a maximum spanning tree (Prim) over the relative poses.
void PropagateSpanningTree(size_t num_images, const std::vector<RelativePose>& edges,
                           std::vector<Eigen::Matrix3d>* rotations, std::vector<int>* component) {
  std::vector<std::vector<size_t>> incident(num_images);
  for (size_t e = 0; e < edges.size(); ++e) {
    incident[edges[e].i].push_back(e);
    incident[edges[e].j].push_back(e);
  }
  component->assign(num_images, -1);
  rotations->assign(num_images, Eigen::Matrix3d::Identity());
  int num_components = 0;
  for (size_t root = 0; root < num_images; ++root) {
    if ((*component)[root] >= 0 || incident[root].empty()) continue;
    const int c = num_components++;
    (*component)[root] = c;
    std::vector<std::pair<int, size_t>> heap;  // (inliers, edge)
    auto push = [&](size_t v) {
      for (size_t e : incident[v]) {
        heap.push_back({edges[e].num_inliers, e});
        std::push_heap(heap.begin(), heap.end());
      }
    };
    push(root);
    while (!heap.empty()) {
      std::pop_heap(heap.begin(), heap.end());
      const RelativePose& edge = edges[heap.back().second];
      heap.pop_back();
      const bool i_in = (*component)[edge.i] >= 0, j_in = (*component)[edge.j] >= 0;
      if (i_in == j_in) continue;
      if (i_in) {
        (*rotations)[edge.j] = edge.R_ij * (*rotations)[edge.i];
        (*component)[edge.j] = c;
        push(edge.j);
      } else {
        (*rotations)[edge.i] = edge.R_ij.transpose() * (*rotations)[edge.j];
        (*component)[edge.i] = c;
        push(edge.i);
      }
    }
  }
}

void RefineRotations(const std::vector<RelativePose>& edges,
                     const RotationAveragingOptions& options,
                     std::vector<Eigen::Matrix3d>* rotations, const std::vector<int>& component) {
  std::vector<std::vector<size_t>> incident(rotations->size());
  for (size_t e = 0; e < edges.size(); ++e) {
    incident[edges[e].i].push_back(e);
    incident[edges[e].j].push_back(e);
  }
  for (int iteration = 0; iteration < options.num_refinement_iterations; ++iteration) {
    for (size_t v = 0; v < rotations->size(); ++v) {
      if (component[v] < 0) continue;
      Eigen::Matrix3d sum = Eigen::Matrix3d::Zero();
      for (size_t e : incident[v]) {
        const RelativePose& edge = edges[e];
        const Eigen::Matrix3d predicted =
            edge.i == v ? Eigen::Matrix3d(edge.R_ij.transpose() * (*rotations)[edge.j])
                        : Eigen::Matrix3d(edge.R_ij * (*rotations)[edge.i]);
        if (RotationAngleDeg(predicted, (*rotations)[v]) > options.max_residual_deg) continue;
        sum += std::sqrt(double(edge.num_inliers)) * predicted;
      }
      if (sum.norm() > 0) (*rotations)[v] = ProjectToRotation(sum);
    }
  }
}

}  // namespace

void AverageClusterRotations(const Scene& scene, const std::vector<uint32_t>& cluster,
                             const std::vector<RelativePose>& edges,
                             const RotationAveragingOptions& options,
                             const std::vector<Eigen::Matrix3d>& fallback,
                             std::vector<Eigen::Matrix3d>* rotations, std::vector<int>* component) {
  *rotations = fallback;
  component->assign(cluster.size(), -1);
  std::vector<Eigen::Matrix3d> relative;
  std::vector<int> tree;
  PropagateSpanningTree(cluster.size(), edges, &relative, &tree);
  RefineRotations(edges, options, &relative, tree);

  // Per spanning-tree component: Q (ENU -> tree frame) from a = Q b, with
  // a = R~_j^T t_ij (tree frame) and b = unit(gps_i - gps_j) (ENU), plus
  // the weak prior that the viewing axis R~^T e_z points down.
  const int num_components = tree.empty() ? 0 : *std::max_element(tree.begin(), tree.end()) + 1;
  for (int c = 0; c < num_components; ++c) {
    std::vector<Eigen::Vector3d> a, b;
    std::vector<double> w;
    for (const RelativePose& edge : edges) {
      if (tree[edge.i] != c) continue;
      const Eigen::Vector3d baseline =
          scene.images[cluster[edge.i]].gps_enu - scene.images[cluster[edge.j]].gps_enu;
      if (baseline.norm() < options.min_gps_baseline_m) continue;
      a.push_back(relative[edge.j].transpose() * edge.t_ij);
      b.push_back(baseline.normalized());
      w.push_back(1.0);
    }
    const size_t num_baselines = a.size();
    size_t num_members = 0;
    for (size_t k = 0; k < cluster.size(); ++k) {
      if (tree[k] != c) continue;
      ++num_members;
      a.push_back(relative[k].transpose() * Eigen::Vector3d::UnitZ());
      b.push_back(-Eigen::Vector3d::UnitZ());
      w.push_back(options.down_prior_weight * std::max<size_t>(1, num_baselines) /
                  std::max<size_t>(1, cluster.size()));
    }
    if (num_members < 2) continue;
    Eigen::Matrix3d Q = Eigen::Matrix3d::Identity();
    for (int iteration = 0; iteration < 4; ++iteration) {
      Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
      for (size_t n = 0; n < a.size(); ++n) H += w[n] * b[n] * a[n].transpose();
      Q = ProjectToRotation(H.transpose());
      // Down-weight baselines pointing the wrong way (GPS noise on short
      // baselines, bad pairs): angle above 20 degrees -> out.
      for (size_t n = 0; n < num_baselines; ++n) {
        const double cosine = std::clamp((Q * b[n]).dot(a[n]), -1.0, 1.0);
        w[n] = std::acos(cosine) < 20.0 * M_PI / 180.0 ? 1.0 : 0.0;
      }
    }
    for (size_t k = 0; k < cluster.size(); ++k) {
      if (tree[k] != c) continue;
      (*rotations)[k] = relative[k] * Q;
      (*component)[k] = c;
    }
  }
}

void RotationAveragingOptions::Check() const {
  relative_pose.Check();
  CheckOption(num_refinement_iterations >= 0, num_refinement_iterations,
              "num_refinement_iterations", ">= 0");
  CheckOption(IsFiniteAbove(max_residual_deg, 0), max_residual_deg, "max_residual_deg", "> 0");
  CheckOption(IsFiniteAtLeast(min_gps_baseline_m, 0), min_gps_baseline_m, "min_gps_baseline_m",
              ">= 0");
  CheckOption(IsFiniteAtLeast(down_prior_weight, 0), down_prior_weight, "down_prior_weight",
              ">= 0");
}

}  // namespace deepaat
