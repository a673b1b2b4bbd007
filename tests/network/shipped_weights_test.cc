// The shipped weights on a freshly simulated survey that no training block
// used (seed 9001; training used 1001-1014 and 2001-2003): outlier F1 must
// beat the trivial all-inlier classifier, rotations must be far better than
// chance and the predicted camera centres must be closer to the truth than
// the GPS. The bounds are the measured figures with a stated margin (below);
// the figures are printed.
#include <gtest/gtest.h>

#include "colmap_ext/geometry/pose.h"
#include "network/torch_inference.h"
#include "network/training.h"
#include "tests/test_util.h"

namespace deepaat {
namespace {

TEST(NetworkShippedWeights, BeatAllInlierBaselineOnHeldOutSurvey) {
  test::TempDir dir;
  const std::string survey = dir / "survey";
  const test::CommandResult result = test::RunCommand(
      test::DeepaatBinary() + " simulate --output_path " + survey +
      " --num_images 110 --seed 9001 --write_plot 0 --Features.num_keypoints 800"
      " --Flight.altitude_agl_m 90 --Flight.heading_deg 40 --Gps.bias_horizontal_m 2"
      " --Gps.noise_horizontal_m 1.5");
  ASSERT_EQ(result.exit_code, 0) << result.output;

  const TrainingBlock block(survey, TrainingBlockOptions());
  std::vector<uint32_t> images = block.candidate_images();
  const TrainingSample sample = MakeSample(block, BuildClusterInput(block.scene(), images));
  const TorchNetwork network(NetworkOptions{0.5f}, DefaultWeightsPath());
  const ClusterPrediction prediction = network.Predict(sample.input, 2);

  double tp = 0, fp = 0, fn = 0, tn = 0;
  for (size_t i = 0; i < prediction.inlier_scores.size(); ++i) {
    const bool truth = sample.labels[i].item<float>() > 0.5f;
    const bool inlier = prediction.IsInlier(i);
    tp += inlier && truth;
    fp += inlier && !truth;
    fn += !inlier && truth;
    tn += !inlier && !truth;
  }
  const double f1 = 2 * tp / (2 * tp + fp + fn);
  const double inlier_fraction = (tp + fn) / (tp + fp + fn + tn);
  const double all_inlier_f1 = 2 * inlier_fraction / (1 + inlier_fraction);

  double rotation_error = 0, position_error = 0, gps_error = 0;
  for (size_t m = 0; m < images.size(); ++m) {
    rotation_error += RotationAngleDeg(prediction.rotations[m], block.TargetRotation(images[m]));
    position_error += (prediction.centers[m] - block.TargetCenter(images[m])).norm();
    gps_error += (sample.input.gps_enu[m] - block.TargetCenter(images[m])).norm();
  }
  const double n = static_cast<double>(images.size());
  rotation_error /= n;
  position_error /= n;
  gps_error /= n;
  std::printf(
      "held-out survey: %zu images, %zu observations, F1 %.4f (all-inlier %.4f), "
      "rotation %.2f deg, position %.2f m (GPS %.2f m)\n",
      images.size(), sample.input.NumObservations(), f1, all_inlier_f1, rotation_error,
      position_error, gps_error);
  // Measured with the shipped weights (2026-12-20): F1 0.9579 against all-inlier 0.9188,
  // rotation 2.76 deg, position 4.62 m against the GPS' 4.71 m. The margins
  // (F1 0.009, rotation 0.54 deg, position 1 %) leave room for another
  // machine's rounding, not for other weights doing worse.
  EXPECT_GT(f1, all_inlier_f1 + 0.03);
  EXPECT_LT(rotation_error, 3.3);
  EXPECT_LT(position_error, 0.99 * gps_error);
}

}  // namespace
}  // namespace deepaat
