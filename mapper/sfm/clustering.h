#pragma once
// Normalized-cut clustering of the image graph (Shi & Malik): connected
// components first, then recursive spectral bisection of every part larger
// than max_cluster_size. The Fiedler vector of the sparse normalised
// Laplacian comes from Lanczos iterations (restarted, fully
// reorthogonalised), so 5,000 images take well under a second; the split
// is the best normalised-cut threshold along it inside a balance window.
#include <cstdint>
#include <vector>

#include "mapper/sfm/image_graph.h"

namespace deepaat {

struct ClusteringOptions {
  int max_cluster_size = 100;
  // Each side of a bisection keeps at least this fraction of the vertices.
  double min_balance = 0.4;
  // Clusters smaller than this are merged into their most strongly
  // connected neighbour cluster when the result still fits max_cluster_size.
  int min_cluster_size = 5;
  int lanczos_steps = 60;
  int lanczos_restarts = 3;

  // Throws InvalidOptionError (colmap_ext/util/option_check.h) naming the
  // first field with a bad value.
  void Check() const;
};

struct ClusteringStats {
  size_t num_components = 0;
  size_t num_bisections = 0;
  size_t num_merges = 0;
  double cut_weight = 0.0;  // weight of edges between different clusters
};

// Partitions all vertices of `graph`; each cluster sorted ascending,
// clusters ordered by size (largest first). Every vertex is in exactly one
// cluster; a cluster never crosses connected components.
std::vector<std::vector<uint32_t>> ClusterImageGraph(const ImageGraph& graph,
                                                     const ClusteringOptions& options,
                                                     ClusteringStats* stats = nullptr);

// The Fiedler vector of the normalised Laplacian of a connected graph,
// scaled to the generalised eigenproblem L f = lambda D f (f_i = y_i /
// sqrt(d_i)). Exposed for tests.
std::vector<double> FiedlerVector(const ImageGraph& graph, const ClusteringOptions& options);

}  // namespace deepaat
