#include "mapper/sfm/image_graph.h"

#include <algorithm>
#include <numeric>

#include "colmap_ext/util/error.h"

namespace deepaat {

ImageGraph::ImageGraph(size_t num_vertices, const std::vector<ImagePair>& pairs) {
  std::vector<size_t> counts(num_vertices + 1, 0);
  for (const ImagePair& pair : pairs) {
    if (pair.image_index1 >= num_vertices || pair.image_index2 >= num_vertices) {
      throw Error("image graph: pair references image index out of range");
    }
    if (pair.image_index1 == pair.image_index2) continue;
    ++counts[pair.image_index1 + 1];
    ++counts[pair.image_index2 + 1];
  }
  std::partial_sum(counts.begin(), counts.end(), counts.begin());
  std::vector<ImageGraphEdge> raw(counts.back());
  std::vector<size_t> fill(counts.begin(), counts.end() - 1);
  for (const ImagePair& pair : pairs) {
    if (pair.image_index1 == pair.image_index2) continue;
    raw[fill[pair.image_index1]++] = {pair.image_index2, double(pair.num_inliers)};
    raw[fill[pair.image_index2]++] = {pair.image_index1, double(pair.num_inliers)};
  }
  // Sort each row and merge duplicate pairs.
  offsets_.assign(num_vertices + 1, 0);
  edges_.reserve(raw.size());
  for (size_t v = 0; v < num_vertices; ++v) {
    auto begin = raw.begin() + counts[v], end = raw.begin() + counts[v + 1];
    std::sort(begin, end,
              [](const ImageGraphEdge& a, const ImageGraphEdge& b) { return a.vertex < b.vertex; });
    for (auto it = begin; it != end; ++it) {
      if (edges_.size() > offsets_[v] && edges_.back().vertex == it->vertex) {
        edges_.back().weight += it->weight;
      } else {
        edges_.push_back(*it);
      }
    }
    offsets_[v + 1] = edges_.size();
  }
}

double ImageGraph::Degree(uint32_t v) const {
  double degree = 0.0;
  for (const ImageGraphEdge* e = Begin(v); e != End(v); ++e) degree += e->weight;
  return degree;
}

ImageGraph ImageGraph::Induced(const std::vector<uint32_t>& vertices) const {
  constexpr uint32_t kAbsent = UINT32_MAX;
  std::vector<uint32_t> local(NumVertices(), kAbsent);
  for (size_t i = 0; i < vertices.size(); ++i) local[vertices[i]] = uint32_t(i);
  ImageGraph sub;
  sub.offsets_.assign(vertices.size() + 1, 0);
  for (size_t i = 0; i < vertices.size(); ++i) {
    for (const ImageGraphEdge* e = Begin(vertices[i]); e != End(vertices[i]); ++e) {
      if (local[e->vertex] != kAbsent) sub.edges_.push_back({local[e->vertex], e->weight});
    }
    sub.offsets_[i + 1] = sub.edges_.size();
  }
  return sub;
}

ImageGraph BuildImageGraph(const Scene& scene) {
  return ImageGraph(scene.images.size(), scene.image_pairs);
}

std::vector<std::vector<uint32_t>> ConnectedComponents(const ImageGraph& graph) {
  const size_t n = graph.NumVertices();
  std::vector<bool> seen(n, false);
  std::vector<std::vector<uint32_t>> components;
  std::vector<uint32_t> stack;
  for (uint32_t start = 0; start < n; ++start) {
    if (seen[start]) continue;
    std::vector<uint32_t> component;
    seen[start] = true;
    stack.push_back(start);
    while (!stack.empty()) {
      const uint32_t v = stack.back();
      stack.pop_back();
      component.push_back(v);
      for (const ImageGraphEdge* e = graph.Begin(v); e != graph.End(v); ++e) {
        if (!seen[e->vertex]) {
          seen[e->vertex] = true;
          stack.push_back(e->vertex);
        }
      }
    }
    std::sort(component.begin(), component.end());
    components.push_back(std::move(component));
  }
  std::stable_sort(components.begin(), components.end(),
                   [](const auto& a, const auto& b) { return a.size() > b.size(); });
  return components;
}

}  // namespace deepaat
