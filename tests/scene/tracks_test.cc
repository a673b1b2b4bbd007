#include "mapper/scene/tracks.h"

#include <gtest/gtest.h>

#include "colmap_ext/util/error.h"

namespace deepaat {
namespace {

// A pair with `rows` (keypoint1, keypoint2) plus `filler` extra matches on
// keypoints 100.. (to reach a match count without touching the tracks under test).
FeatureMatches Matches(const std::vector<std::pair<uint32_t, uint32_t>>& rows, int filler = 0) {
  FeatureMatches matches(rows.size() + filler, 2);
  for (size_t r = 0; r < rows.size(); ++r) matches.row(r) << rows[r].first, rows[r].second;
  for (int f = 0; f < filler; ++f) matches.row(rows.size() + f) << 100 + f, 100 + f;
  return matches;
}

ImagePair Pair(uint32_t a, uint32_t b, const FeatureMatches& matches) {
  return {a, b, static_cast<uint32_t>(matches.rows())};
}

const Track* FindTrack(const std::vector<Track>& tracks, uint32_t image, uint32_t keypoint) {
  for (const Track& track : tracks) {
    for (const TrackObservation& obs : track.observations) {
      if (obs.image_index == image && obs.point2D_idx == keypoint) return &track;
    }
  }
  return nullptr;
}

TEST(TracksTest, TransitiveMatchesFormOneTrack) {
  const std::vector<size_t> num_keypoints = {200, 200, 200};
  std::vector<FeatureMatches> matches = {Matches({{1, 2}}, 20), Matches({{2, 7}}, 20)};
  std::vector<ImagePair> pairs = {Pair(0, 1, matches[0]), Pair(1, 2, matches[1])};
  TrackBuilderStats stats;
  const std::vector<Track> tracks =
      BuildTracks(num_keypoints, pairs, matches, TrackBuilderOptions(), &stats);
  const Track* track = FindTrack(tracks, 0, 1);
  ASSERT_NE(track, nullptr);
  ASSERT_EQ(track->observations.size(), 3u);
  EXPECT_EQ(track->observations[0].image_index, 0u);
  EXPECT_EQ(track->observations[1].image_index, 1u);
  EXPECT_EQ(track->observations[1].point2D_idx, 2u);
  EXPECT_EQ(track->observations[2].image_index, 2u);
  EXPECT_EQ(track->observations[2].point2D_idx, 7u);
  // Filler keypoints 100+f are chained through all three images too.
  EXPECT_EQ(tracks.size(), 21u);
  EXPECT_EQ(stats.num_tracks, 21u);
  EXPECT_EQ(stats.num_conflicting_tracks, 0u);
}

TEST(TracksTest, PairsBelowMinNumMatchesAreIgnored) {
  const std::vector<size_t> num_keypoints = {200, 200, 200};
  std::vector<FeatureMatches> matches = {Matches({{1, 2}}, 20), Matches({{2, 7}}, 10)};
  std::vector<ImagePair> pairs = {Pair(0, 1, matches[0]), Pair(1, 2, matches[1])};
  const std::vector<Track> tracks =
      BuildTracks(num_keypoints, pairs, matches, TrackBuilderOptions());  // 15
  const Track* track = FindTrack(tracks, 0, 1);
  ASSERT_NE(track, nullptr);
  EXPECT_EQ(track->observations.size(), 2u);
  EXPECT_EQ(FindTrack(tracks, 2, 7), nullptr);
}

TEST(TracksTest, ConflictingComponentIsSplitAtTheWeakestLink) {
  // 0:0 - 1:0 - 2:0 - 3:0 is one physical point seen by strong pairs; a
  // weak pair (2, 3) also matches 3:0 <-> 2:5 ... and (3, 0) links 3:0 to
  // 0:9, putting keypoints 0 and 9 of image 0 into one component.
  const std::vector<size_t> num_keypoints = {200, 200, 200, 200};
  std::vector<FeatureMatches> matches = {
      Matches({{0, 0}}, 40),  // (0, 1) strong
      Matches({{0, 0}}, 40),  // (1, 2) strong
      Matches({{0, 0}}, 30),  // (2, 3)
      Matches({{9, 0}}, 16),  // (0, 3) weak: the wrong match 0:9 <-> 3:0
  };
  std::vector<ImagePair> pairs = {Pair(0, 1, matches[0]), Pair(1, 2, matches[1]),
                                  Pair(2, 3, matches[2]), Pair(0, 3, matches[3])};
  TrackBuilderStats stats;
  const std::vector<Track> tracks =
      BuildTracks(num_keypoints, pairs, matches, TrackBuilderOptions(), &stats);
  EXPECT_GE(stats.num_conflicting_tracks, 1u);
  const Track* track = FindTrack(tracks, 0, 0);
  ASSERT_NE(track, nullptr);
  ASSERT_EQ(track->observations.size(), 4u);
  for (uint32_t i = 0; i < 4; ++i) {
    EXPECT_EQ(track->observations[i].image_index, i);
    EXPECT_EQ(track->observations[i].point2D_idx, 0u);
  }
  // 0:9 lost its only link and is dropped (a one-observation track).
  EXPECT_EQ(FindTrack(tracks, 0, 9), nullptr);
  EXPECT_GE(stats.num_dropped_observations, 1u);
  // Every track has at most one keypoint per image.
  for (const Track& t : tracks) {
    for (size_t k = 1; k < t.observations.size(); ++k) {
      EXPECT_LT(t.observations[k - 1].image_index, t.observations[k].image_index);
    }
  }
}

TEST(TracksTest, ConflictInsideOnePairIsSplit) {
  // Two keypoints of image 1 both matched to 0:3 (a pair-internal conflict).
  const std::vector<size_t> num_keypoints = {200, 200, 200};
  std::vector<FeatureMatches> matches = {Matches({{3, 4}, {3, 5}}, 20), Matches({{5, 8}}, 20)};
  std::vector<ImagePair> pairs = {Pair(0, 1, matches[0]), Pair(1, 2, matches[1])};
  TrackBuilderStats stats;
  const std::vector<Track> tracks =
      BuildTracks(num_keypoints, pairs, matches, TrackBuilderOptions(), &stats);
  EXPECT_EQ(stats.num_conflicting_tracks, 1u);
  for (const Track& t : tracks) {
    for (size_t k = 1; k < t.observations.size(); ++k) {
      EXPECT_LT(t.observations[k - 1].image_index, t.observations[k].image_index);
    }
  }
  EXPECT_NE(FindTrack(tracks, 0, 3), nullptr);
  EXPECT_NE(FindTrack(tracks, 2, 8), nullptr);
}

TEST(TracksTest, BadKeypointIndexIsAnError) {
  const std::vector<size_t> num_keypoints = {10, 10};
  std::vector<FeatureMatches> matches = {Matches({{1, 50}})};
  std::vector<ImagePair> pairs = {Pair(0, 1, matches[0])};
  TrackBuilderOptions options;
  options.min_num_matches = 1;
  EXPECT_THROW(BuildTracks(num_keypoints, pairs, matches, options), Error);
}

TEST(TracksTest, ScalesToLargeInputs) {
  // 1,000 images x 4,000 keypoints, each image matched to its 6 successors
  // with 1,000 matches: 6M matches through flat arrays.
  const size_t num_images = 1000, num_kp = 4000;
  const std::vector<size_t> num_keypoints(num_images, num_kp);
  std::vector<ImagePair> pairs;
  std::vector<FeatureMatches> matches;
  for (uint32_t i = 0; i < num_images; ++i) {
    for (uint32_t d = 1; d <= 6 && i + d < num_images; ++d) {
      FeatureMatches m(1000, 2);
      for (int r = 0; r < 1000; ++r) {
        // Keypoint k of image i is the point (k + 7 * i) mod num_kp.
        const uint32_t point = (r * 4 + i) % num_kp;
        m.row(r) << (point + num_kp - (7 * i) % num_kp) % num_kp,
            (point + num_kp - (7 * (i + d)) % num_kp) % num_kp;
      }
      pairs.push_back({i, i + d, 1000});
      matches.push_back(std::move(m));
    }
  }
  TrackBuilderStats stats;
  const std::vector<Track> tracks =
      BuildTracks(num_keypoints, pairs, matches, TrackBuilderOptions(), &stats);
  EXPECT_EQ(stats.num_conflicting_tracks, 0u);
  EXPECT_GT(tracks.size(), 1000u);
  size_t observations = 0;
  for (const Track& track : tracks) observations += track.observations.size();
  EXPECT_GT(observations, num_images * 1000);
}

}  // namespace
}  // namespace deepaat
