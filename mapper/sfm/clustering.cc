#include "mapper/sfm/clustering.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <unordered_map>

#include "colmap_ext/util/error.h"
#include "colmap_ext/util/option_check.h"

namespace deepaat {
namespace {

// y = S x with S = (I + D^-1/2 W D^-1/2) / 2: eigenvalues in [0, 1], the
// largest (1) belongs to sqrt(d), the next one to the Fiedler vector.
void ApplyShiftedOperator(const ImageGraph& graph, const Eigen::VectorXd& inv_sqrt_degree,
                          const Eigen::VectorXd& x, Eigen::VectorXd* y) {
  const Eigen::Index n = x.size();
  y->resize(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    double sum = 0.0;
    for (const ImageGraphEdge* e = graph.Begin(uint32_t(i)); e != graph.End(uint32_t(i)); ++e) {
      sum += e->weight * inv_sqrt_degree[e->vertex] * x[e->vertex];
    }
    (*y)[i] = 0.5 * (x[i] + inv_sqrt_degree[i] * sum);
  }
}

// Lanczos for the largest eigenvector of S restricted to the complement of
// `deflate` (unit norm), restarted from the best Ritz vector.
Eigen::VectorXd DeflatedLanczos(const ImageGraph& graph, const Eigen::VectorXd& inv_sqrt_degree,
                                const Eigen::VectorXd& deflate, const ClusteringOptions& options) {
  const Eigen::Index n = deflate.size();
  const int steps = int(std::min<Eigen::Index>(options.lanczos_steps, n - 1));
  auto project = [&](Eigen::VectorXd* v) { *v -= deflate.dot(*v) * deflate; };

  std::mt19937 rng(42);  // deterministic clustering
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  Eigen::VectorXd start(n);
  for (Eigen::Index i = 0; i < n; ++i) start[i] = uniform(rng);

  Eigen::VectorXd ritz = start;
  for (int restart = 0; restart <= options.lanczos_restarts; ++restart) {
    project(&ritz);
    if (ritz.norm() < 1e-12) break;
    Eigen::MatrixXd basis(n, steps);
    std::vector<double> alpha, beta;
    basis.col(0) = ritz.normalized();
    Eigen::VectorXd w;
    int k = 0;
    for (; k < steps; ++k) {
      ApplyShiftedOperator(graph, inv_sqrt_degree, basis.col(k), &w);
      project(&w);
      alpha.push_back(basis.col(k).dot(w));
      // Full reorthogonalisation (twice is enough) keeps the basis clean.
      for (int pass = 0; pass < 2; ++pass) {
        w -= basis.leftCols(k + 1) * (basis.leftCols(k + 1).transpose() * w);
      }
      const double b = w.norm();
      if (k + 1 == steps || b < 1e-10) {
        ++k;
        break;
      }
      beta.push_back(b);
      basis.col(k + 1) = w / b;
    }
    Eigen::MatrixXd tridiagonal = Eigen::MatrixXd::Zero(k, k);
    for (int i = 0; i < k; ++i) {
      tridiagonal(i, i) = alpha[i];
      if (i + 1 < k) tridiagonal(i, i + 1) = tridiagonal(i + 1, i) = beta[i];
    }
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> solver(tridiagonal);
    ritz = basis.leftCols(k) * solver.eigenvectors().col(k - 1);
    // Residual check: stop restarting once the Ritz pair is accurate.
    Eigen::VectorXd s_ritz;
    ApplyShiftedOperator(graph, inv_sqrt_degree, ritz, &s_ritz);
    project(&s_ritz);
    if ((s_ritz - solver.eigenvalues()[k - 1] * ritz).norm() < 1e-6) break;
  }
  return ritz;
}

// Best normalised cut along the sorted Fiedler vector within the balance
// window. Returns a side flag per vertex (true = first part).
std::vector<bool> SweepCut(const ImageGraph& graph, const std::vector<double>& fiedler,
                           const ClusteringOptions& options) {
  const size_t n = graph.NumVertices();
  std::vector<uint32_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](uint32_t a, uint32_t b) { return fiedler[a] < fiedler[b]; });
  std::vector<double> degree(n);
  double volume = 0.0;
  for (uint32_t v = 0; v < n; ++v) volume += degree[v] = graph.Degree(v);

  const size_t lo = std::max<size_t>(1, size_t(std::ceil(options.min_balance * double(n))));
  const size_t hi = std::max(lo, n - lo);
  std::vector<bool> in_first(n, false);
  double cut = 0.0, volume_first = 0.0;
  double best_ncut = std::numeric_limits<double>::infinity();
  size_t best_size = lo;
  for (size_t k = 1; k <= hi; ++k) {
    const uint32_t v = order[k - 1];
    for (const ImageGraphEdge* e = graph.Begin(v); e != graph.End(v); ++e) {
      cut += in_first[e->vertex] ? -e->weight : e->weight;
    }
    in_first[v] = true;
    volume_first += degree[v];
    if (k < lo) continue;
    const double volume_second = volume - volume_first;
    const double ncut = (volume_first > 0 && volume_second > 0)
                            ? cut / volume_first + cut / volume_second
                            : std::numeric_limits<double>::infinity();
    if (ncut < best_ncut) {
      best_ncut = ncut;
      best_size = k;
    }
  }
  std::vector<bool> side(n, false);
  for (size_t k = 0; k < best_size; ++k) side[order[k]] = true;
  return side;
}

class Clusterer {
 public:
  Clusterer(const ImageGraph& graph, const ClusteringOptions& options, ClusteringStats* stats)
      : graph_(graph), options_(options), stats_(stats) {}

  // `vertices` are ids of graph_, sorted.
  void Split(const std::vector<uint32_t>& vertices, bool known_connected) {
    if (vertices.size() <= size_t(options_.max_cluster_size)) {
      clusters_.push_back(vertices);
      return;
    }
    const ImageGraph sub = graph_.Induced(vertices);
    if (!known_connected) {
      const auto components = ConnectedComponents(sub);
      if (components.size() > 1) {
        for (const auto& component : components) Split(Globalise(vertices, component), true);
        return;
      }
    }
    const std::vector<bool> side = SweepCut(sub, FiedlerVector(sub, options_), options_);
    std::vector<uint32_t> first, second;
    for (size_t i = 0; i < vertices.size(); ++i) {
      (side[i] ? first : second).push_back(vertices[i]);
    }
    ++stats_->num_bisections;
    Split(first, false);
    Split(second, false);
  }

  std::vector<std::vector<uint32_t>> TakeClusters() { return std::move(clusters_); }

 private:
  static std::vector<uint32_t> Globalise(const std::vector<uint32_t>& vertices,
                                         const std::vector<uint32_t>& local) {
    std::vector<uint32_t> global;
    global.reserve(local.size());
    for (uint32_t i : local) global.push_back(vertices[i]);
    std::sort(global.begin(), global.end());
    return global;
  }

  const ImageGraph& graph_;
  const ClusteringOptions& options_;
  ClusteringStats* stats_;
  std::vector<std::vector<uint32_t>> clusters_;
};

// Merges clusters below min_cluster_size into the neighbour cluster they
// share most match weight with, if the union fits max_cluster_size.
void MergeSmallClusters(const ImageGraph& graph, const ClusteringOptions& options,
                        std::vector<std::vector<uint32_t>>* clusters, ClusteringStats* stats) {
  std::vector<size_t> cluster_of(graph.NumVertices());
  for (size_t c = 0; c < clusters->size(); ++c) {
    for (uint32_t v : (*clusters)[c]) cluster_of[v] = c;
  }
  for (size_t c = 0; c < clusters->size(); ++c) {
    std::vector<uint32_t>& small = (*clusters)[c];
    if (small.empty() || small.size() >= size_t(options.min_cluster_size)) continue;
    std::unordered_map<size_t, double> link;
    for (uint32_t v : small) {
      for (const ImageGraphEdge* e = graph.Begin(v); e != graph.End(v); ++e) {
        if (cluster_of[e->vertex] != c) link[cluster_of[e->vertex]] += e->weight;
      }
    }
    size_t best = c;
    double best_weight = 0.0;
    for (const auto& [other, weight] : link) {
      const size_t merged = (*clusters)[other].size() + small.size();
      if (merged <= size_t(options.max_cluster_size) &&
          (weight > best_weight || (weight == best_weight && other < best))) {
        best = other;
        best_weight = weight;
      }
    }
    if (best == c) continue;
    std::vector<uint32_t>& target = (*clusters)[best];
    for (uint32_t v : small) cluster_of[v] = best;
    target.insert(target.end(), small.begin(), small.end());
    std::sort(target.begin(), target.end());
    small.clear();
    ++stats->num_merges;
  }
  clusters->erase(std::remove_if(clusters->begin(), clusters->end(),
                                 [](const auto& cluster) { return cluster.empty(); }),
                  clusters->end());
}

}  // namespace

std::vector<double> FiedlerVector(const ImageGraph& graph, const ClusteringOptions& options) {
  const size_t n = graph.NumVertices();
  if (n < 2) return std::vector<double>(n, 0.0);
  Eigen::VectorXd sqrt_degree(n), inv_sqrt_degree(n);
  for (uint32_t v = 0; v < n; ++v) {
    const double d = graph.Degree(v);
    sqrt_degree[v] = std::sqrt(d);
    inv_sqrt_degree[v] = d > 0 ? 1.0 / sqrt_degree[v] : 0.0;
  }
  if (sqrt_degree.norm() == 0.0) throw Error("clustering: graph without edge weight");
  const Eigen::VectorXd y =
      DeflatedLanczos(graph, inv_sqrt_degree, sqrt_degree.normalized(), options);
  std::vector<double> fiedler(n);
  for (size_t i = 0; i < n; ++i) fiedler[i] = y[i] * inv_sqrt_degree[i];
  return fiedler;
}

std::vector<std::vector<uint32_t>> ClusterImageGraph(const ImageGraph& graph,
                                                     const ClusteringOptions& options,
                                                     ClusteringStats* stats) {
  if (options.max_cluster_size < 2) throw Error("clustering: max_cluster_size must be >= 2");
  if (!(options.min_balance > 0.0 && options.min_balance <= 0.5)) {
    throw Error("clustering: min_balance must be in (0, 0.5]");
  }
  ClusteringStats local_stats;
  if (stats == nullptr) stats = &local_stats;
  *stats = ClusteringStats();
  Clusterer clusterer(graph, options, stats);
  const auto components = ConnectedComponents(graph);
  stats->num_components = components.size();
  for (const auto& component : components) clusterer.Split(component, true);
  std::vector<std::vector<uint32_t>> clusters = clusterer.TakeClusters();
  MergeSmallClusters(graph, options, &clusters, stats);
  std::stable_sort(clusters.begin(), clusters.end(),
                   [](const auto& a, const auto& b) { return a.size() > b.size(); });

  std::vector<size_t> cluster_of(graph.NumVertices());
  for (size_t c = 0; c < clusters.size(); ++c) {
    for (uint32_t v : clusters[c]) cluster_of[v] = c;
  }
  for (uint32_t v = 0; v < graph.NumVertices(); ++v) {
    for (const ImageGraphEdge* e = graph.Begin(v); e != graph.End(v); ++e) {
      if (e->vertex > v && cluster_of[e->vertex] != cluster_of[v]) stats->cut_weight += e->weight;
    }
  }
  return clusters;
}

void ClusteringOptions::Check() const {
  CheckOption(max_cluster_size >= 2, max_cluster_size, "max_cluster_size", ">= 2");
  CheckOption(IsFiniteAbove(min_balance, 0) && min_balance <= 0.5, min_balance, "min_balance",
              "in (0, 0.5]");
  CheckOption(min_cluster_size >= 0, min_cluster_size, "min_cluster_size", ">= 0");
  CheckOption(lanczos_steps >= 1, lanczos_steps, "lanczos_steps", ">= 1");
  CheckOption(lanczos_restarts >= 0, lanczos_restarts, "lanczos_restarts", ">= 0");
}

}  // namespace deepaat
