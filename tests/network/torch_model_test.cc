// The model's structure: permutation equivariance over cameras and points,
// and that its gradients flow (a small model overfits one sample).
#include "network/torch_model.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <numeric>
#include <random>

#include "network/rotation_representation.h"
#include "network/rotation_tensors.h"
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

TEST(NetworkModel, CombinedSegmentTermsMatchGathersAndTheirGradients) {
  torch::manual_seed(4);
  const TrainingSample sample = test::SyntheticSample(6, 30, 3, 2);
  const SparseStructure s = ToModelInput(sample.input, 1.0 / 128).structure;
  const int64_t d = 5;
  auto leaf = [](torch::Tensor t) { return t.requires_grad_(true); };
  const torch::Tensor rows = leaf(torch::randn({s.num_observations(), d}));
  const torch::Tensor per_point = leaf(torch::randn({s.num_points(), d}));
  const torch::Tensor per_camera = leaf(torch::randn({s.num_cameras(), d}));
  const torch::Tensor global = leaf(torch::randn({1, d}));
  const torch::Tensor weights = torch::randn({s.num_observations(), d});

  const torch::Tensor fused = CombineSegmentTerms(rows, per_point, per_camera, global, 0.25, s);
  const torch::Tensor reference = (rows + per_point.index_select(0, s.pt_idx()) +
                                   per_camera.index_select(0, s.cam_idx()) + global) *
                                  0.25;
  EXPECT_TRUE(torch::allclose(fused, reference, 1e-5, 1e-6));

  const std::vector<torch::Tensor> inputs = {rows, per_point, per_camera, global};
  const auto fused_grads = torch::autograd::grad({(fused * weights).sum()}, inputs);
  const auto reference_grads = torch::autograd::grad({(reference * weights).sum()}, inputs);
  for (size_t k = 0; k < inputs.size(); ++k) {
    EXPECT_TRUE(torch::allclose(fused_grads[k], reference_grads[k], 1e-5, 1e-5)) << "input " << k;
  }
}

TEST(NetworkModel, ContextNormMatchesCentringByGathersAndItsGradient) {
  torch::manual_seed(5);
  const TrainingSample sample = test::SyntheticSample(6, 30, 3, 8);
  const SparseStructure s = ToModelInput(sample.input, 1.0 / 128).structure;
  const torch::Tensor rows = torch::randn({s.num_observations(), 4}).requires_grad_(true);
  const torch::Tensor weights = torch::randn({s.num_observations(), 8});

  const torch::Tensor fused = ContextNorm(rows, s);
  const torch::Tensor reference =
      torch::cat({rows - s.points.Mean(rows).index_select(0, s.pt_idx()),
                  rows - s.cameras.Mean(rows).index_select(0, s.cam_idx())},
                 1);
  EXPECT_TRUE(torch::allclose(fused, reference, 1e-5, 1e-6));
  const auto fused_grad = torch::autograd::grad({(fused * weights).sum()}, {rows});
  const auto reference_grad = torch::autograd::grad({(reference * weights).sum()}, {rows});
  EXPECT_TRUE(torch::allclose(fused_grad[0], reference_grad[0], 1e-5, 1e-5));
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
    permuted.descriptor_rows[r] = sample.input.descriptor_rows[from];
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

// Nadir cameras over flat ground with different headings: the polar
// rotation of a camera's mean view-geometry block is its heading.
TEST(NetworkModel, ViewGeometryFeaturesHoldTheCameraHeading) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> uniform(-1.5, 1.5);
  std::vector<Eigen::Vector2d> points(400);
  for (Eigen::Vector2d& p : points) p = {uniform(rng), uniform(rng)};
  std::vector<Eigen::Vector2d> centres;
  std::vector<double> headings;
  for (int row = -2; row <= 2; ++row) {
    for (int col = -2; col <= 2; ++col) {
      centres.push_back({0.4 * col, 0.4 * row});
      headings.push_back(0.3 * (5 * (row + 2) + col + 2) - 3.0);  // -3 .. 4.2 rad
    }
  }
  std::vector<int64_t> cam_idx, pt_idx;
  std::vector<float> xy;
  for (size_t m = 0; m < centres.size(); ++m) {
    const Eigen::Rotation2Dd world_to_image(-headings[m]);
    for (size_t n = 0; n < points.size(); ++n) {
      const Eigen::Vector2d ground = points[n] - centres[m];
      if (ground.norm() > 0.7) continue;                        // footprint
      const Eigen::Vector2d x = world_to_image * ground / 1.0;  // height 1
      cam_idx.push_back(int64_t(m));
      pt_idx.push_back(int64_t(n));
      xy.push_back(float(x.x()));
      xy.push_back(float(x.y()));
    }
  }
  const int64_t nnz = int64_t(cam_idx.size());
  const SparseStructure s(torch::tensor(cam_idx), torch::tensor(pt_idx), int64_t(centres.size()),
                          int64_t(points.size()));
  std::vector<float> gps;
  for (const Eigen::Vector2d& c : centres) gps.insert(gps.end(), {float(c.x()), float(c.y()), 0.f});
  const torch::Tensor features = ViewGeometryFeatures(
      torch::tensor(xy).reshape({nnz, 2}),
      TowardTrack(torch::tensor(gps).reshape({int64_t(centres.size()), 3}), s));
  const torch::Tensor mean = s.cameras.Mean(features).to(torch::kFloat64).contiguous();
  const double* f = mean.data_ptr<double>();
  // Interior cameras (their tracks' mean GPS is not biased by the edge).
  for (int m : {6, 7, 8, 11, 12, 13, 16, 17, 18}) {
    // Block [x (2) x toward (3)]: rows x, columns east/north of toward.
    Eigen::Matrix2d block;
    block << f[6 * m + 0], f[6 * m + 1], f[6 * m + 3], f[6 * m + 4];
    const Eigen::JacobiSVD<Eigen::Matrix2d> svd(block, Eigen::ComputeFullU | Eigen::ComputeFullV);
    const Eigen::Matrix2d rotation = svd.matrixU() * svd.matrixV().transpose();
    // toward = track mean - camera = ground offset: block ~ R(-heading) * S.
    const double angle = std::atan2(rotation(1, 0), rotation(0, 0));
    const double error = std::remainder(angle + headings[m], 2 * M_PI);
    EXPECT_LT(std::abs(error) * 180 / M_PI, 5.0) << "camera " << m;
  }
}

// A block-wide GPS bias cannot be seen in the images: the offsets only
// reshape the GPS (mean-free), and a common shift of the targets costs nothing.
TEST(NetworkModel, PositionOffsetsAreMeanFreeAndIgnoreACommonTargetShift) {
  torch::manual_seed(4);
  TrainingSample sample = test::SyntheticSample(9, 60, 4, 7);
  DeepAATModel model(SmallModel());
  c10::InferenceMode guard;
  const ModelOutput output = model->forward(ToModelInput(sample.input, 1.0 / 128));
  EXPECT_GT(output.offsets.abs().max().item<float>(), 1e-4);  // not trivially zero
  EXPECT_LT(output.offsets.mean(0).abs().max().item<float>(), 1e-6);
  const double before = ComputeLoss(output, sample).position;
  sample.target_offsets = sample.target_offsets + torch::tensor({{0.3f, -0.2f, 0.5f}});
  EXPECT_NEAR(ComputeLoss(output, sample).position, before, 1e-5 * std::max(1.0, before));
  sample.target_offsets[0][0] += 0.1f;  // a change of shape does cost
  EXPECT_GT(std::abs(ComputeLoss(output, sample).position - before), 1e-4);
}

// The batched torch helpers of the 6-D head are the Eigen ones
// (rotation_representation.h), and the 6-D loss is sin(theta / 2).
TEST(NetworkModel, SixDHeadTensorsMatchTheEigenRepresentation) {
  torch::manual_seed(5);
  const torch::Tensor six_d = torch::randn({50, 6}, torch::kFloat64);
  const torch::Tensor quats = torch::nn::functional::normalize(
      torch::randn({50, 4}, torch::kFloat64), torch::nn::functional::NormalizeFuncOptions().dim(1));
  const torch::Tensor from_six_d = SixDToMatrices(six_d);
  const torch::Tensor from_quats = QuaternionsToMatrices(quats);
  for (int64_t m = 0; m < 50; ++m) {
    SixD values;
    for (int k = 0; k < 6; ++k) values[k] = six_d[m][k].item<double>();
    const Eigen::Matrix3d expected = RotationFromSixD(values);
    const Eigen::Quaterniond q(quats[m][0].item<double>(), quats[m][1].item<double>(),
                               quats[m][2].item<double>(), quats[m][3].item<double>());
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) {
        ASSERT_NEAR(from_six_d[m][r][c].item<double>(), expected(r, c), 1e-12);
        ASSERT_NEAR(from_quats[m][r][c].item<double>(), q.toRotationMatrix()(r, c), 1e-12);
      }
    }
  }
  EXPECT_LT(RotationAnglesDeg(from_quats, from_quats).max().item<double>(), 1e-4);

  TrainingSample sample = test::SyntheticSample(6, 40, 3, 4);
  ModelOutput output;
  output.logits = torch::zeros({static_cast<int64_t>(sample.input.NumObservations())});
  output.offsets = torch::zeros({6, 3});
  // 6-D output = 2 x the target's columns (scale is free) -> no rotation loss.
  const torch::Tensor target = QuaternionsToMatrices(sample.target_quats);
  output.six_d = 2 * torch::cat({target.select(2, 0), target.select(2, 1)}, 1);
  sample.target_offsets.zero_();
  EXPECT_NEAR(ComputeLoss(output, sample).rotation, 0.0, 1e-6);
  // Every camera 20 deg off about its optical axis: loss sin(10 deg).
  const double angle = 20 * M_PI / 180;
  const torch::Tensor turn = torch::tensor({{std::cos(angle), -std::sin(angle), 0.0},
                                            {std::sin(angle), std::cos(angle), 0.0},
                                            {0.0, 0.0, 1.0}},
                                           torch::kFloat32);
  const torch::Tensor turned = torch::matmul(turn, target);
  output.six_d = torch::cat({turned.select(2, 0), turned.select(2, 1)}, 1);
  EXPECT_NEAR(ComputeLoss(output, sample).rotation, std::sin(angle / 2), 1e-5);
  Metrics metrics;
  metrics.Add(output, sample);
  EXPECT_NEAR(metrics.RotationErrorDeg(), 20.0, 1e-2);
}

class SmallModelOverfits : public ::testing::TestWithParam<RotationOutput> {};

TEST_P(SmallModelOverfits, OneSample) {
  torch::manual_seed(2);
  const TrainingSample sample = test::SyntheticSample(8, 80, 4, 21);
  ModelOptions options = SmallModel();
  options.rotation_output = GetParam();
  DeepAATModel model(options);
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
  std::printf("overfit (%s): loss %.4f -> %.4f (%.1fx)\n", RotationOutputName(GetParam()).c_str(),
              first, last, first / last);
  EXPECT_LT(last, first / 10.0);
}

TEST(NetworkTraining, ANonFiniteLossChangesNoWeight) {
  torch::manual_seed(3);
  const TrainingSample sample = test::SyntheticSample(8, 80, 4, 22);
  DeepAATModel model(SmallModel());
  torch::optim::Adam optimizer(model->parameters(), torch::optim::AdamOptions(1e-3));
  const ModelInput input = ToModelInput(sample.input, 1.0 / 128);
  auto weights = [&] {
    std::vector<torch::Tensor> copies;
    for (const torch::Tensor& parameter : model->parameters()) copies.push_back(parameter.clone());
    return copies;
  };
  auto unchanged = [&](const std::vector<torch::Tensor>& before) {
    const std::vector<torch::Tensor> after = weights();
    for (size_t k = 0; k < before.size(); ++k) {
      if (!torch::equal(before[k], after[k])) return false;
    }
    return true;
  };
  const std::vector<torch::Tensor> start = weights();
  const torch::Tensor loss = ComputeLoss(model->forward(input), sample).total;
  EXPECT_FALSE(OptimizerStepIfFinite(loss * std::nan(""), model, &optimizer));
  EXPECT_TRUE(unchanged(start));
  // A finite loss whose gradient is not: d sqrt(x) / dx at x = 0.
  const torch::Tensor weight = model->parameters()[0];
  const torch::Tensor finite_loss_infinite_gradient =
      ComputeLoss(model->forward(input), sample).total +
      torch::sqrt(weight - weight.detach()).sum();
  ASSERT_TRUE(std::isfinite(finite_loss_infinite_gradient.item<double>()));
  EXPECT_FALSE(OptimizerStepIfFinite(finite_loss_infinite_gradient, model, &optimizer));
  EXPECT_TRUE(unchanged(start));
  EXPECT_TRUE(
      OptimizerStepIfFinite(ComputeLoss(model->forward(input), sample).total, model, &optimizer));
  EXPECT_FALSE(unchanged(start));
  for (const torch::Tensor& parameter : model->parameters()) {
    EXPECT_TRUE(torch::isfinite(parameter).all().item<bool>());
  }
}

INSTANTIATE_TEST_SUITE_P(RotationOutputs, SmallModelOverfits,
                         ::testing::Values(RotationOutput::kQuaternion, RotationOutput::kSixD),
                         [](const auto& info) {
                           return info.param == RotationOutput::kSixD ? "SixD" : "Quaternion";
                         });

}  // namespace
}  // namespace deepaat
