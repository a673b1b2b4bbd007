#include "mapper/scene/tracks.h"

#include <algorithm>
#include <cstdint>
#include <limits>
#include <numeric>
#include <string>
#include <unordered_map>

#include "colmap_ext/error.h"
#include "mapper/scene/union_find.h"

namespace deepaat {
namespace {

struct Edge {
  uint32_t strength;  // inliers of the image pair the match comes from
  uint32_t node1, node2;
};

// Splits one conflicting component (two keypoints of one image) into
// consistent tracks: its matches are merged strongest image pair first, and
// a merge that would put two keypoints of one image into a set is refused.
// A wrong match (repeated texture, a bad pair) is usually the weakest link,
// so the physical tracks survive it intact instead of being dropped.
class ComponentSplitter {
 public:
  // `nodes` sorted, `images[i]` the image of nodes[i]; `edges` between
  // them. Appends the resulting sets (node lists) to `sets`.
  void Split(const std::vector<uint32_t>& nodes, const std::vector<uint32_t>& images,
             std::vector<Edge>* edges, std::vector<std::vector<uint32_t>>* sets) {
    images_ = &images;
    const size_t n = nodes.size();
    sets_.Reset(n);
    members_.assign(n, {});
    for (size_t i = 0; i < n; ++i) members_[i] = {static_cast<uint32_t>(i)};
    auto local = [&nodes](uint32_t node) {
      return static_cast<uint32_t>(std::lower_bound(nodes.begin(), nodes.end(), node) -
                                   nodes.begin());
    };
    std::stable_sort(edges->begin(), edges->end(),
                     [](const Edge& a, const Edge& b) { return a.strength > b.strength; });
    for (const Edge& edge : *edges) {
      uint32_t a = sets_.Find(local(edge.node1));
      uint32_t b = sets_.Find(local(edge.node2));
      if (a == b || SharesImage(a, b)) continue;
      if (members_[a].size() < members_[b].size()) std::swap(a, b);
      sets_.Link(a, b);
      members_[a].insert(members_[a].end(), members_[b].begin(), members_[b].end());
      members_[b].clear();
    }
    for (size_t i = 0; i < n; ++i) {
      if (!sets_.IsRoot(static_cast<uint32_t>(i))) continue;
      std::vector<uint32_t> set;
      for (uint32_t m : members_[i]) set.push_back(nodes[m]);
      sets->push_back(std::move(set));
    }
  }

 private:
  bool SharesImage(uint32_t a, uint32_t b) const {
    for (uint32_t ma : members_[a]) {
      for (uint32_t mb : members_[b]) {
        if ((*images_)[ma] == (*images_)[mb]) return true;
      }
    }
    return false;
  }

  const std::vector<uint32_t>* images_ = nullptr;
  UnionFind sets_;  // over indices into `nodes`
  std::vector<std::vector<uint32_t>> members_;
};

}  // namespace

std::vector<Track> BuildTracks(const std::vector<size_t>& num_keypoints_per_image,
                               const std::vector<ImagePair>& pairs,
                               const std::vector<FeatureMatches>& pair_matches,
                               const TrackBuilderOptions& options, TrackBuilderStats* stats) {
  if (pairs.size() != pair_matches.size()) {
    throw Error("BuildTracks: " + std::to_string(pairs.size()) + " pairs but " +
                std::to_string(pair_matches.size()) + " match lists");
  }
  const size_t num_images = num_keypoints_per_image.size();
  std::vector<uint64_t> offsets(num_images + 1, 0);
  for (size_t i = 0; i < num_images; ++i) {
    offsets[i + 1] = offsets[i] + num_keypoints_per_image[i];
  }
  if (offsets.back() >= std::numeric_limits<uint32_t>::max()) {
    throw Error("BuildTracks: " + std::to_string(offsets.back()) +
                " keypoints in total exceed the 2^32 limit of the track builder");
  }
  const size_t num_nodes = offsets.back();

  auto usable = [&](size_t p) {
    return pair_matches[p].rows() >= options.min_num_matches &&
           pairs[p].image_index1 != pairs[p].image_index2;
  };
  auto node_of = [&](size_t p, int row, int col) {
    const uint32_t image = col == 0 ? pairs[p].image_index1 : pairs[p].image_index2;
    const uint32_t keypoint = pair_matches[p](row, col);
    if (image >= num_images || keypoint >= num_keypoints_per_image[image]) {
      throw Error("BuildTracks: match of pair " + std::to_string(p) + " names keypoint " +
                  std::to_string(keypoint) + " of image index " + std::to_string(image) +
                  ", which does not exist");
    }
    return static_cast<uint32_t>(offsets[image] + keypoint);
  };

  // 1. Union of all inlier matches of the usable pairs; collect matched nodes.
  // (A flag per node, not a sorted list of matched nodes: sorting two
  // entries per match cost testerarm's 1.2 M matches 0.1 s.)
  UnionFind union_find(num_nodes);
  std::vector<uint8_t> is_matched(num_nodes, 0);
  for (size_t p = 0; p < pairs.size(); ++p) {
    if (!usable(p)) continue;
    for (int r = 0; r < pair_matches[p].rows(); ++r) {
      const uint32_t a = node_of(p, r, 0), b = node_of(p, r, 1);
      union_find.Union(a, b);
      is_matched[a] = is_matched[b] = 1;
    }
  }
  std::vector<uint32_t> matched_nodes;
  for (size_t node = 0; node < num_nodes; ++node) {
    if (is_matched[node]) matched_nodes.push_back(static_cast<uint32_t>(node));
  }
  std::vector<uint8_t>().swap(is_matched);

  auto image_of = [&](uint32_t node) {
    return static_cast<uint32_t>(
        std::upper_bound(offsets.begin(), offsets.end(), static_cast<uint64_t>(node)) -
        offsets.begin() - 1);
  };

  // 2. Group nodes by root: (root, node) sorted, nodes stay sorted by image.
  std::vector<std::pair<uint32_t, uint32_t>> by_root(matched_nodes.size());
  for (size_t i = 0; i < matched_nodes.size(); ++i) {
    by_root[i] = {union_find.Find(matched_nodes[i]), matched_nodes[i]};
  }
  std::vector<uint32_t>().swap(matched_nodes);
  std::sort(by_root.begin(), by_root.end());

  TrackBuilderStats local_stats;
  std::vector<Track> tracks;
  std::vector<uint32_t> conflicting_roots;
  auto emit = [&](const std::vector<uint32_t>& nodes) {
    if (static_cast<int>(nodes.size()) < std::max(2, options.min_track_length)) {
      local_stats.num_dropped_observations += nodes.size();
      return;
    }
    Track track;
    track.observations.reserve(nodes.size());
    for (uint32_t node : nodes) {
      const uint32_t image = image_of(node);
      track.observations.push_back({image, static_cast<uint32_t>(node - offsets[image])});
    }
    std::sort(track.observations.begin(), track.observations.end(),
              [](const TrackObservation& a, const TrackObservation& b) {
                return a.image_index < b.image_index;
              });
    tracks.push_back(std::move(track));
  };

  std::vector<uint32_t> nodes;
  for (size_t begin = 0; begin < by_root.size();) {
    size_t end = begin;
    nodes.clear();
    bool conflict = false;
    uint32_t last_image = std::numeric_limits<uint32_t>::max();
    while (end < by_root.size() && by_root[end].first == by_root[begin].first) {
      const uint32_t image = image_of(by_root[end].second);
      conflict |= image == last_image;  // nodes sorted => same image adjacent
      last_image = image;
      nodes.push_back(by_root[end].second);
      ++end;
    }
    if (conflict) {
      conflicting_roots.push_back(by_root[begin].first);
    } else {
      emit(nodes);
    }
    begin = end;
  }
  local_stats.num_conflicting_tracks = conflicting_roots.size();

  // 3. Split the conflicting components (usually a small fraction).
  if (!conflicting_roots.empty()) {
    // Gather each one's edges (component by root: a lookup per match).
    std::vector<std::vector<Edge>> edges(conflicting_roots.size());
    std::vector<std::vector<uint32_t>> component_nodes(conflicting_roots.size());
    std::unordered_map<uint32_t, int> component_by_root;
    for (size_t c = 0; c < conflicting_roots.size(); ++c) {
      component_by_root[conflicting_roots[c]] = static_cast<int>(c);
    }
    auto component_of = [&](uint32_t root) {
      const auto it = component_by_root.find(root);
      return it == component_by_root.end() ? -1 : it->second;
    };
    for (size_t p = 0; p < pairs.size(); ++p) {
      if (!usable(p)) continue;
      const uint32_t strength = static_cast<uint32_t>(pair_matches[p].rows());
      for (int r = 0; r < pair_matches[p].rows(); ++r) {
        const uint32_t a = node_of(p, r, 0), b = node_of(p, r, 1);
        const int c = component_of(union_find.Find(a));
        if (c >= 0) edges[c].push_back({strength, a, b});
      }
    }
    for (const auto& entry : by_root) {
      const int c = component_of(entry.first);
      if (c >= 0) component_nodes[c].push_back(entry.second);
    }
    ComponentSplitter splitter;
    std::vector<std::vector<uint32_t>> sets;
    std::vector<uint32_t> images;
    for (size_t c = 0; c < conflicting_roots.size(); ++c) {
      images.clear();
      for (uint32_t node : component_nodes[c]) images.push_back(image_of(node));
      sets.clear();
      splitter.Split(component_nodes[c], images, &edges[c], &sets);
      for (auto& set : sets) {
        std::sort(set.begin(), set.end());
        emit(set);
      }
    }
  }

  // Deterministic order: by first observation.
  std::sort(tracks.begin(), tracks.end(), [](const Track& a, const Track& b) {
    const TrackObservation& x = a.observations.front();
    const TrackObservation& y = b.observations.front();
    return x.image_index != y.image_index ? x.image_index < y.image_index
                                          : x.point2D_idx < y.point2D_idx;
  });
  local_stats.num_tracks = tracks.size();
  if (stats != nullptr) *stats = local_stats;
  return tracks;
}

}  // namespace deepaat
