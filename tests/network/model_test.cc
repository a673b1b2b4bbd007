// The model's structure: permutation equivariance over cameras and points,
// and that its gradients flow (a small model overfits one sample).
#include <gtest/gtest.h>

#include <numeric>

#include "network/model.h"
#include "network/tensors.h"
#include "network/training.h"
#include "tests/network/synthetic.h"

namespace deepaat {
namespace {

ModelOptions SmallModel() {
  ModelOptions options;
  options.width = 32;
  options.depth = 2;
  return options;
}

TEST(NetworkModel, PositionalEncodingKeepsRawValueAndOctaves) {
  const torch::Tensor x = torch::tensor({{0.25f, -0.5f}});
  const torch::Tensor e = PositionalEncoding(x, 4);
  ASSERT_EQ(e.size(1), 2 * (1 + 2 * 4));
  EXPECT_FLOAT_EQ(e[0][0].item<float>(), 0.25f);
  EXPECT_NEAR(e[0][2].item<float>(), std::sin(M_PI * 0.25), 1e-6);  // sin(2^0 pi x), column 0
  EXPECT_NEAR(e[0][2 + 2 * 3].item<float>(), std::sin(8 * M_PI * 0.25), 1e-5);
}

TEST(NetworkModel, SegmentMeansMatchDenseMeans) {
  torch::manual_seed(3);
  const TrainingSample sample = test::SyntheticSample(7, 40, 3, 11);
  const ModelInput input = ToModelInput(sample.input, 1.0 / 128);
  const torch::Tensor x = torch::randn({input.structure.num_observations(), 5});
  const torch::Tensor camera_mean = input.structure.cameras.Mean(x);
  for (int64_t m = 0; m < 7; ++m) {
    const torch::Tensor rows = x.index({input.structure.cam_idx() == m});
    EXPECT_TRUE(torch::allclose(camera_mean[m], rows.mean(0), 1e-5, 1e-6));
  }
  const torch::Tensor point_mean = input.structure.points.Mean(x);
  for (int64_t n = 0; n < 40; n += 7) {
    const torch::Tensor rows = x.index({input.structure.pt_idx() == n});
    EXPECT_TRUE(torch::allclose(point_mean[n], rows.mean(0), 1e-5, 1e-6));
  }
}

TEST(NetworkModel, PermutingCamerasAndPointsPermutesEveryOutput) {
  torch::manual_seed(1);
  const TrainingSample sample = test::SyntheticSample(9, 60, 4, 5);
  DeepAATModel model(SmallModel());
  c10::InferenceMode guard;
  const ModelOutput original = model->forward(ToModelInput(sample.input, 1.0 / 128));

  // Permute cameras and points, and the row order of the observations.
  std::mt19937_64 rng(9);
  std::vector<uint32_t> camera_perm(9), point_perm(60), row_perm(sample.input.NumObservations());
  std::iota(camera_perm.begin(), camera_perm.end(), 0u);
  std::iota(point_perm.begin(), point_perm.end(), 0u);
  std::iota(row_perm.begin(), row_perm.end(), 0u);
  std::shuffle(camera_perm.begin(), camera_perm.end(), rng);
  std::shuffle(point_perm.begin(), point_perm.end(), rng);
  std::shuffle(row_perm.begin(), row_perm.end(), rng);
  ClusterInput permuted = sample.input;
  for (size_t m = 0; m < 9; ++m) permuted.gps_enu[camera_perm[m]] = sample.input.gps_enu[m];
  for (size_t r = 0; r < row_perm.size(); ++r) {
    const size_t from = row_perm[r];
    ClusterObservation obs = sample.input.observations[from];
    obs.camera = camera_perm[obs.camera];
    obs.point = point_perm[obs.point];
    permuted.observations[r] = obs;
    std::copy_n(&sample.input.measurements[2 * from], 2, &permuted.measurements[2 * r]);
    std::copy_n(&sample.input.descriptors[128 * from], 128, &permuted.descriptors[128 * r]);
  }
  const ModelOutput result = model->forward(ToModelInput(permuted, 1.0 / 128));

  for (size_t r = 0; r < row_perm.size(); ++r) {
    EXPECT_NEAR(result.logits[r].item<float>(), original.logits[row_perm[r]].item<float>(), 1e-4);
  }
  for (size_t m = 0; m < 9; ++m) {
    EXPECT_TRUE(torch::allclose(result.quats[camera_perm[m]], original.quats[m], 1e-4, 1e-5));
    EXPECT_TRUE(torch::allclose(result.offsets[camera_perm[m]], original.offsets[m], 1e-4, 1e-5));
  }
  // The outputs are not trivially constant (equivariance would then be vacuous).
  EXPECT_GT(original.logits.std().item<float>(), 1e-3);
  EXPECT_GT((original.quats[0] - original.quats[1]).abs().max().item<float>(), 1e-4);
}

TEST(NetworkModel, SmallModelOverfitsOneSample) {
  torch::manual_seed(2);
  const TrainingSample sample = test::SyntheticSample(8, 80, 4, 21);
  DeepAATModel model(SmallModel());
  torch::optim::Adam optimizer(model->parameters(), torch::optim::AdamOptions(3e-3));
  const ModelInput input = ToModelInput(sample.input, 1.0 / 128);
  double first = 0, last = 0;
  for (int step = 0; step < 120; ++step) {
    const LossTerms loss = ComputeLoss(model->forward(input), sample);
    if (step == 0) first = loss.total.item<double>();
    last = loss.total.item<double>();
    optimizer.zero_grad();
    loss.total.backward();
    optimizer.step();
  }
  std::printf("overfit: loss %.4f -> %.4f (%.1fx)\n", first, last, first / last);
  EXPECT_LT(last, first / 10.0);
}

}  // namespace
}  // namespace deepaat
