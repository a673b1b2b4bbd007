#include "mapper/scene/tracks.h"

#include <algorithm>
#include <cstdint>
#include <limits>
#include <numeric>
#include <string>
#include <unordered_map>

#include "colmap_ext/util/error.h"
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

// Every keypoint of every image as one node id: the image's offset plus
// the keypoint's index.
class KeypointNodes {
 public:
  explicit KeypointNodes(const std::vector<size_t>& num_keypoints_per_image)
      : num_keypoints_(num_keypoints_per_image), offsets_(num_keypoints_per_image.size() + 1, 0) {
    for (size_t i = 0; i < num_keypoints_.size(); ++i) {
      offsets_[i + 1] = offsets_[i] + num_keypoints_[i];
    }
    if (offsets_.back() >= std::numeric_limits<uint32_t>::max()) {
      throw Error("BuildTracks: " + std::to_string(offsets_.back()) +
                  " keypoints in total exceed the 2^32 limit of the track builder");
    }
  }
  size_t size() const { return offsets_.back(); }
  // `pair` names the match in the error for a keypoint that does not exist.
  uint32_t Node(uint32_t image, uint32_t keypoint, size_t pair) const {
    if (image >= num_keypoints_.size() || keypoint >= num_keypoints_[image]) {
      throw Error("BuildTracks: match of pair " + std::to_string(pair) + " names keypoint " +
                  std::to_string(keypoint) + " of image index " + std::to_string(image) +
                  ", which does not exist");
    }
    return static_cast<uint32_t>(offsets_[image] + keypoint);
  }
  uint32_t ImageOf(uint32_t node) const {
    return static_cast<uint32_t>(
        std::upper_bound(offsets_.begin(), offsets_.end(), static_cast<uint64_t>(node)) -
        offsets_.begin() - 1);
  }
  TrackObservation Observation(uint32_t node) const {
    const uint32_t image = ImageOf(node);
    return {image, static_cast<uint32_t>(node - offsets_[image])};
  }

 private:
  const std::vector<size_t>& num_keypoints_;
  std::vector<uint64_t> offsets_;
};

// The inlier matches of the usable pairs (enough matches, two images), as
// edges between keypoint nodes.
struct MatchEdges {
  const std::vector<ImagePair>& pairs;
  const std::vector<FeatureMatches>& pair_matches;
  const KeypointNodes& nodes;
  int min_num_matches;

  // f(strength, node1, node2) for every match, pair by pair.
  template <typename F>
  void ForEach(F f) const {
    for (size_t p = 0; p < pairs.size(); ++p) {
      if (pair_matches[p].rows() < min_num_matches ||
          pairs[p].image_index1 == pairs[p].image_index2) {
        continue;
      }
      const uint32_t strength = static_cast<uint32_t>(pair_matches[p].rows());
      for (int r = 0; r < pair_matches[p].rows(); ++r) {
        f(strength, nodes.Node(pairs[p].image_index1, pair_matches[p](r, 0), p),
          nodes.Node(pairs[p].image_index2, pair_matches[p](r, 1), p));
      }
    }
  }
};

// Joins the nodes of every match; returns the matched nodes as (root, node)
// sorted, so that each component's nodes are adjacent and sorted by image.
// A flag per node, not a sorted list of matched nodes, which would sort two
// entries per match.
std::vector<std::pair<uint32_t, uint32_t>> JoinMatchedNodes(const MatchEdges& edges,
                                                            UnionFind* union_find) {
  std::vector<uint8_t> is_matched(edges.nodes.size(), 0);
  edges.ForEach([&](uint32_t, uint32_t a, uint32_t b) {
    union_find->Union(a, b);
    is_matched[a] = is_matched[b] = 1;
  });
  std::vector<std::pair<uint32_t, uint32_t>> by_root;
  for (size_t node = 0; node < is_matched.size(); ++node) {
    if (is_matched[node]) by_root.push_back({0, static_cast<uint32_t>(node)});
  }
  for (auto& entry : by_root) entry.first = union_find->Find(entry.second);
  std::sort(by_root.begin(), by_root.end());
  return by_root;
}

// Turns node sets into tracks (observations by image), dropping the short.
class TrackEmitter {
 public:
  TrackEmitter(const KeypointNodes& nodes, int min_track_length, TrackBuilderStats* stats)
      : nodes_(nodes), min_length_(std::max(2, min_track_length)), stats_(stats) {}
  void Emit(const std::vector<uint32_t>& set) {
    if (static_cast<int>(set.size()) < min_length_) {
      stats_->num_dropped_observations += set.size();
      return;
    }
    Track track;
    track.observations.reserve(set.size());
    for (uint32_t node : set) track.observations.push_back(nodes_.Observation(node));
    std::sort(track.observations.begin(), track.observations.end(),
              [](const TrackObservation& a, const TrackObservation& b) {
                return a.image_index < b.image_index;
              });
    tracks_.push_back(std::move(track));
  }
  std::vector<Track> TakeTracks() { return std::move(tracks_); }

 private:
  const KeypointNodes& nodes_;
  int min_length_;
  TrackBuilderStats* stats_;
  std::vector<Track> tracks_;
};

// Emits every component without two keypoints of one image; returns the
// roots of the others.
std::vector<uint32_t> EmitConsistentComponents(
    const KeypointNodes& nodes, const std::vector<std::pair<uint32_t, uint32_t>>& by_root,
    TrackEmitter* emitter) {
  std::vector<uint32_t> conflicting_roots;
  std::vector<uint32_t> component;
  for (size_t begin = 0; begin < by_root.size();) {
    size_t end = begin;
    component.clear();
    bool conflict = false;
    uint32_t last_image = std::numeric_limits<uint32_t>::max();
    while (end < by_root.size() && by_root[end].first == by_root[begin].first) {
      const uint32_t image = nodes.ImageOf(by_root[end].second);
      conflict |= image == last_image;  // nodes sorted => same image adjacent
      last_image = image;
      component.push_back(by_root[end].second);
      ++end;
    }
    if (conflict) {
      conflicting_roots.push_back(by_root[begin].first);
    } else {
      emitter->Emit(component);
    }
    begin = end;
  }
  return conflicting_roots;
}

// Splits the conflicting components (usually a small fraction) into
// consistent tracks, gathering each one's edges (component by root: a
// lookup per match).
void SplitConflictingComponents(const MatchEdges& match_edges, UnionFind* union_find,
                                const std::vector<std::pair<uint32_t, uint32_t>>& by_root,
                                const std::vector<uint32_t>& conflicting_roots,
                                TrackEmitter* emitter) {
  std::unordered_map<uint32_t, int> component_by_root;
  for (size_t c = 0; c < conflicting_roots.size(); ++c) {
    component_by_root[conflicting_roots[c]] = static_cast<int>(c);
  }
  auto component_of = [&](uint32_t root) {
    const auto it = component_by_root.find(root);
    return it == component_by_root.end() ? -1 : it->second;
  };
  std::vector<std::vector<Edge>> edges(conflicting_roots.size());
  match_edges.ForEach([&](uint32_t strength, uint32_t a, uint32_t b) {
    const int c = component_of(union_find->Find(a));
    if (c >= 0) edges[c].push_back({strength, a, b});
  });
  std::vector<std::vector<uint32_t>> component_nodes(conflicting_roots.size());
  for (const auto& entry : by_root) {
    const int c = component_of(entry.first);
    if (c >= 0) component_nodes[c].push_back(entry.second);
  }
  ComponentSplitter splitter;
  std::vector<std::vector<uint32_t>> sets;
  std::vector<uint32_t> images;
  for (size_t c = 0; c < conflicting_roots.size(); ++c) {
    images.clear();
    for (uint32_t node : component_nodes[c]) images.push_back(match_edges.nodes.ImageOf(node));
    sets.clear();
    splitter.Split(component_nodes[c], images, &edges[c], &sets);
    for (auto& set : sets) {
      std::sort(set.begin(), set.end());
      emitter->Emit(set);
    }
  }
}

}  // namespace

std::vector<Track> BuildTracks(const std::vector<size_t>& num_keypoints_per_image,
                               const std::vector<ImagePair>& pairs,
                               const std::vector<FeatureMatches>& pair_matches,
                               const TrackBuilderOptions& options, TrackBuilderStats* stats) {
  if (pairs.size() != pair_matches.size()) {
    throw Error("BuildTracks: " + std::to_string(pairs.size()) + " pairs but " +
                std::to_string(pair_matches.size()) + " match lists");
  }
  const KeypointNodes nodes(num_keypoints_per_image);
  const MatchEdges edges{pairs, pair_matches, nodes, options.min_num_matches};
  UnionFind union_find(nodes.size());
  const std::vector<std::pair<uint32_t, uint32_t>> by_root = JoinMatchedNodes(edges, &union_find);

  TrackBuilderStats local_stats;
  TrackEmitter emitter(nodes, options.min_track_length, &local_stats);
  const std::vector<uint32_t> conflicting_roots =
      EmitConsistentComponents(nodes, by_root, &emitter);
  local_stats.num_conflicting_tracks = conflicting_roots.size();
  if (!conflicting_roots.empty()) {
    SplitConflictingComponents(edges, &union_find, by_root, conflicting_roots, &emitter);
  }

  // Deterministic order: by first observation.
  std::vector<Track> tracks = emitter.TakeTracks();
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
