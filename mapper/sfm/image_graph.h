#pragma once
// The image graph: one vertex per scene image, an undirected edge per
// verified pair weighted by its number of inlier matches. Stored as CSR
// adjacency so that clustering 5,000 images stays linear in the edges.
#include <cstdint>
#include <vector>

#include "mapper/scene/scene.h"

namespace deepaat {

struct ImageGraphEdge {
  uint32_t vertex = 0;  // neighbour
  double weight = 0.0;
};

class ImageGraph {
 public:
  ImageGraph() = default;
  // Edges (i, j, w) with i != j; duplicates are summed.
  ImageGraph(size_t num_vertices, const std::vector<ImagePair>& pairs);

  size_t NumVertices() const { return offsets_.empty() ? 0 : offsets_.size() - 1; }
  size_t NumEdges() const { return edges_.size() / 2; }
  // Neighbours of v: [Begin(v), End(v)).
  const ImageGraphEdge* Begin(uint32_t v) const { return edges_.data() + offsets_[v]; }
  const ImageGraphEdge* End(uint32_t v) const { return edges_.data() + offsets_[v + 1]; }
  double Degree(uint32_t v) const;  // sum of edge weights

  // Subgraph induced by `vertices` (local ids = positions in `vertices`).
  ImageGraph Induced(const std::vector<uint32_t>& vertices) const;

 private:
  std::vector<size_t> offsets_;
  std::vector<ImageGraphEdge> edges_;
};

ImageGraph BuildImageGraph(const Scene& scene);

// Connected components, largest first (ties: smallest vertex first); each
// component's vertices sorted ascending.
std::vector<std::vector<uint32_t>> ConnectedComponents(const ImageGraph& graph);

}  // namespace deepaat
