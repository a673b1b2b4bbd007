// The global refinement controller on the synthetic survey: BA rounds,
// re-triangulation and the filters (on a real model: real_data_test.cc).
#include "mapper/pipeline/global_refinement.h"

#include <gtest/gtest.h>

#include "mapper/sfm/observation_filters.h"
#include "tests/sfm/synthetic_scene.h"

namespace deepaat {
namespace {

using GlobalRefinementTest = test::TiltedSyntheticSceneTest;

TEST_F(GlobalRefinementTest, FiltersAndRefinesGlobally) {
  const Reconstruction start = test::PerturbModel(synthetic_.ground_truth, 1.0, 1.0, 0.5, 9);
  Reconstruction model = start;
  // Wrong matches: 30 px off in one observation of every 50th track seen
  // at least 4 times (in two views an error along the baseline cannot be
  // told from depth). The scene is what re-triangulation reads: corrupt
  // it identically.
  Scene scene = synthetic_.scene;
  std::vector<size_t> corrupted;
  for (size_t p = 0; p < model.points3D.size(); p += 50) {
    if (model.points3D[p].track.size() < 4) continue;
    const TrackElement& element = model.points3D[p].track[0];
    model.FindImage(element.image_id)->points2D[element.point2D_idx].xy += Eigen::Vector2d(30, 20);
    const TrackObservation& obs = scene.tracks[p].observations[0];
    scene.images[obs.image_index].keypoints[obs.point2D_idx] += Eigen::Vector2d(30, 20);
    corrupted.push_back(p);
  }
  GlobalRefinementOptions options;
  const GlobalRefinementSummary summary =
      RefineGlobally(options, &scene, nullptr, &synthetic_.true_centers, &model);
  ASSERT_EQ(summary.adjustments.size(), 2u);
  EXPECT_LE(model.MeanReprojectionError(), 0.5);
  // No observation left above the threshold, and the wrong ones are gone.
  Reconstruction check = model;
  EXPECT_EQ(FilterObservationsByReprojError(options.max_reproj_error_px, &check), 0u);
  size_t kept_corrupted = 0;
  for (size_t p : corrupted) {
    const TrackObservation& obs = scene.tracks[p].observations[0];
    const Image* image = model.FindImage(scene.images[obs.image_index].image_id);
    kept_corrupted += image->points2D[obs.point2D_idx].point3D_id != kInvalidPoint3DId;
  }
  EXPECT_EQ(kept_corrupted, 0u);
  // Re-triangulation kept the clean observations.
  EXPECT_GT(model.NumObservations(), start.NumObservations() * 95 / 100);
}

}  // namespace
}  // namespace deepaat
