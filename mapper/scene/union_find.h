#pragma once
// Union-find over dense uint32 ids with path halving: the tracks' keypoint
// sets (tracks.cc) and the simulator's ground-truth labels
// (mapper/sim/ground_truth.cc).
#include <cstddef>
#include <cstdint>
#include <numeric>
#include <utility>
#include <vector>

namespace deepaat {

class UnionFind {
 public:
  explicit UnionFind(size_t num_nodes = 0) { Reset(num_nodes); }

  // Every node its own set again.
  void Reset(size_t num_nodes) {
    parent_.resize(num_nodes);
    std::iota(parent_.begin(), parent_.end(), 0u);
  }
  uint32_t Find(uint32_t x) {
    while (parent_[x] != x) {
      parent_[x] = parent_[parent_[x]];
      x = parent_[x];
    }
    return x;
  }
  bool IsRoot(uint32_t x) const { return parent_[x] == x; }
  // Joins the sets of a and b with the smaller root id as the root, which
  // keeps the sets' roots independent of the order of the unions.
  void Union(uint32_t a, uint32_t b) {
    a = Find(a);
    b = Find(b);
    if (a == b) return;
    if (a < b) std::swap(a, b);
    parent_[a] = b;
  }
  // Hangs the root `child` under the root `root`: for callers that choose
  // the root themselves (e.g. the larger set).
  void Link(uint32_t root, uint32_t child) { parent_[child] = root; }

 private:
  std::vector<uint32_t> parent_;
};

}  // namespace deepaat
