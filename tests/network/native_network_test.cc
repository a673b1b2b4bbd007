// The torch-free forward pass (network/native_network.h) against
// libtorch's (the reference): random weights of widths 32/64/128 and depths
// 2/3/4, the architecture switches, and the shipped weights, on a
// structured random cluster, a simulated survey and the bundled real block:
// inlier logits within 1e-4, rotations within 0.01 deg, centres within
// 1 mm. Also: the parameter table equals libtorch's, and `deepaat
// convert_weights` turns a version-2 file into the same network.
#include "network/native_network.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>

#include "colmap_ext/geometry/pose.h"
#include "colmap_ext/util/error.h"
#include "network/native_ops.h"
#include "network/tensors.h"
#include "network/torch_inference.h"
#include "network/torch_model.h"
#include "network/torch_threads.h"
#include "network/torch_weights.h"
#include "network/training.h"
#include "tests/network/synthetic.h"
#include "tests/test_util.h"

namespace deepaat {
namespace {

constexpr double kMaxLogitDifference = 1e-4;
constexpr double kMaxRotationDeg = 0.01;
constexpr double kMaxCentreM = 0.001;

std::vector<float> ToVector(const torch::Tensor& tensor) {
  const torch::Tensor values = tensor.contiguous();
  return std::vector<float>(values.data_ptr<float>(), values.data_ptr<float>() + values.numel());
}

// Both forward passes of the weights at `path` on `input` agree: logits
// within 1e-4, rotations within 0.01 deg, centres within 1 mm, both on
// num_threads threads (libtorch's batch-norm sums depend on its count).
void ExpectEquivalent(const std::string& path, const ClusterInput& input, const std::string& what,
                      int num_threads = 1) {
  SCOPED_TRACE(what);
  WeightsMetadata metadata;
  DeepAATModel reference = LoadWeights(path, &metadata);
  ModelOutput expected_output;
  {
    SetTorchThreads(num_threads);
    c10::InferenceMode guard;
    expected_output = reference->forward(ToModelInput(input, metadata.descriptor_scale));
  }
  const std::vector<float> expected_logits = ToVector(expected_output.logits);
  const NativeNetwork native(NetworkOptions{}, path);
  const NativeOutput output = native.Forward(input, num_threads);
  ASSERT_EQ(output.logits.size(), expected_logits.size());
  double max_logit = 0;
  size_t flipped = 0;
  for (size_t i = 0; i < output.logits.size(); ++i) {
    max_logit = std::max<double>(max_logit, std::abs(output.logits[i] - expected_logits[i]));
    flipped += (output.logits[i] > 0) != (expected_logits[i] > 0);
  }

  const RotationOutput rotation_output = reference->options().rotation_output;
  const ClusterPrediction expected = MakeClusterPrediction(
      input, NetworkOptions{}, ToVector(torch::sigmoid(expected_output.logits)), rotation_output,
      ToVector(rotation_output == RotationOutput::kSixD ? expected_output.six_d
                                                        : expected_output.quats),
      ToVector(expected_output.offsets));
  const ClusterPrediction actual = native.Predict(input, num_threads);
  double max_rotation = 0, max_centre = 0;
  for (size_t m = 0; m < input.NumCameras(); ++m) {
    max_rotation =
        std::max(max_rotation, RotationAngleDeg(actual.rotations[m], expected.rotations[m]));
    max_centre = std::max(max_centre, (actual.centers[m] - expected.centers[m]).norm());
  }
  std::printf(
      "%s: %zu observations, max |logit diff| %.2e, %zu decisions flipped, rotation "
      "%.2e deg, centre %.2e m\n",
      what.c_str(), input.NumObservations(), max_logit, flipped, max_rotation, max_centre);
  EXPECT_LE(max_logit, kMaxLogitDifference);
  EXPECT_LE(max_rotation, kMaxRotationDeg);
  EXPECT_LE(max_centre, kMaxCentreM);
}

// A simulated survey and the bundled real block, shared by the tests.
class NativeNetworkTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    temp_ = new test::TempDir();
    const std::string survey = *temp_ / "survey";
    const test::CommandResult sim = test::RunCommand(
        test::DeepaatBinary() + " simulate --output_path " + survey +
        " --num_images 40 --seed 9002 --write_plot 0 --Features.num_keypoints 600");
    ASSERT_EQ(sim.exit_code, 0) << sim.output;
    simulated_ = new TrainingBlock(survey, TrainingBlockOptions());
    const std::string bundled = test::SharedDataSet("brighton_beach");
    if (!bundled.empty()) real_ = new TrainingBlock(bundled, TrainingBlockOptions());
  }
  static void TearDownTestSuite() {
    delete simulated_;
    delete real_;
    delete temp_;
  }
  static ClusterInput Cluster(const TrainingBlock& block) {
    return BuildClusterInput(block.scene(), block.candidate_images());
  }

  static test::TempDir* temp_;
  static TrainingBlock* simulated_;
  static TrainingBlock* real_;
};
test::TempDir* NativeNetworkTest::temp_ = nullptr;
TrainingBlock* NativeNetworkTest::simulated_ = nullptr;
TrainingBlock* NativeNetworkTest::real_ = nullptr;

TEST_F(NativeNetworkTest, RandomWeightsOfEveryWidthAndDepth) {
  const ClusterInput synthetic = test::SyntheticSample(14, 900, 4, 3).input;
  const ClusterInput simulated = Cluster(*simulated_);
  for (const int64_t width : {32, 64, 128}) {
    for (const int64_t depth : {2, 3, 4}) {
      ModelOptions options;
      options.width = width;
      options.depth = depth;
      torch::manual_seed(width * 10 + depth);
      const std::string path = *temp_ / ("w" + std::to_string(width) + "d" + std::to_string(depth));
      SaveWeights(DeepAATModel(options), WeightsMetadata(), path);
      ExpectEquivalent(path, synthetic, "synthetic " + options.Describe());
      ExpectEquivalent(path, simulated, "simulated " + options.Describe());
      if (real_ != nullptr)
        ExpectEquivalent(path, Cluster(*real_), "brighton_beach " + options.Describe());
    }
  }
}

TEST_F(NativeNetworkTest, EveryArchitectureSwitch) {
  const ClusterInput simulated = Cluster(*simulated_);
  for (int variant = 0; variant < 4; ++variant) {
    ModelOptions options;
    options.width = 48;
    options.depth = 2;
    options.pe_levels = variant == 0 ? 0 : 3;
    options.embed_width = 16;
    options.use_gps = variant != 1;
    options.use_descriptors = variant != 2;
    options.use_view_geometry = variant != 3;
    torch::manual_seed(100 + variant);
    const std::string path = *temp_ / ("variant" + std::to_string(variant));
    SaveWeights(DeepAATModel(options), WeightsMetadata{1.0 / 64, 0}, path);
    ExpectEquivalent(path, simulated, options.Describe());
  }
}

// The 6-D rotation head (issue 20): its native hook against libtorch.
TEST_F(NativeNetworkTest, SixDRotationHead) {
  ModelOptions options;
  options.width = 48;
  options.rotation_output = RotationOutput::kSixD;
  torch::manual_seed(348);
  const std::string path = *temp_ / "six_d";
  SaveWeights(DeepAATModel(options), WeightsMetadata(), path);
  ExpectEquivalent(path, Cluster(*simulated_), "simulated " + options.Describe());
  ExpectEquivalent(path, test::SyntheticSample(14, 900, 4, 3).input,
                   "synthetic " + options.Describe());
}

// The rotation head's camera moments (issue 20), with either head.
TEST_F(NativeNetworkTest, CameraMoments) {
  for (const RotationOutput rotation_output :
       {RotationOutput::kQuaternion, RotationOutput::kSixD}) {
    ModelOptions options;
    options.width = 48;
    options.rotation_output = rotation_output;
    options.camera_moments = true;
    torch::manual_seed(349);
    const std::string path = *temp_ / ("moments_" + RotationOutputName(rotation_output));
    SaveWeights(DeepAATModel(options), WeightsMetadata(), path);
    ExpectEquivalent(path, Cluster(*simulated_), "simulated " + options.Describe());
    ExpectEquivalent(path, test::SyntheticSample(14, 900, 4, 3).input,
                     "synthetic " + options.Describe(), 2);
  }
}

TEST_F(NativeNetworkTest, ShippedWeights) {
  // Two threads: the chunked reductions (one thread is the other tests').
  ExpectEquivalent(DefaultWeightsPath(), Cluster(*simulated_), "shipped, simulated survey", 2);
  ExpectEquivalent(DefaultWeightsPath(), test::SyntheticSample(30, 3000, 5, 11).input,
                   "shipped, synthetic", 2);
  if (real_ == nullptr) GTEST_SKIP() << "shared brighton_beach not found";
  ExpectEquivalent(DefaultWeightsPath(), Cluster(*real_), "shipped, brighton_beach", 2);
  ExpectEquivalent(DefaultWeightsPath(), Cluster(*real_), "shipped, brighton_beach, 1 thread");
}

// The fused kernels must give their separate passes' values to the bit:
// the forward pass's equivalence with libtorch rests on those passes.
TEST(NativeKernels, FusedPassesEqualTheSeparateOnesBitForBit) {
  const int64_t n = 3000, d = 24;
  std::mt19937 random(5);
  std::normal_distribution<float> value(0.7f, 2.0f);
  std::vector<float> storage(n * d), other(n * d);
  for (float& v : storage) v = value(random);
  for (float& v : other) v = value(random);
  std::vector<uint32_t> point(n);
  for (int64_t r = 0; r < n; ++r) point[r] = static_cast<uint32_t>((r * 7919) % 400);
  const native::Segments points(point, 400);
  for (const int threads : {1, 2}) {
    ThreadTeam team(threads);
    std::vector<float> x = storage;
    const native::Rows rows{x.data(), n, d, d};
    // First sums taken by the caller, chunk by chunk in row order.
    const native::StatsChunks chunks = native::StatsChunking(n, team);
    native::ChunkSums sums(chunks.count * d, 0.0f);
    for (int64_t r = 0; r < n; ++r) {
      for (int64_t c = 0; c < d; ++c) sums[(r / chunks.rows) * d + c] += rows.Row(r)[c];
    }
    const native::ChannelStats stats = native::ComputeChannelStats(rows, team);
    const native::ChannelStats taken = native::ComputeChannelStats(rows, team, &sums);
    EXPECT_EQ(stats.mean, taken.mean);
    EXPECT_EQ(stats.inv_std, taken.inv_std);

    // The separate pass: every row standardised on its own.
    auto standardize = [](std::vector<float>& values, const native::Standardization& rule) {
      for (size_t r = 0; r < values.size() / d; ++r) rule.Apply(&values[r * d]);
    };
    const native::Standardization norm(stats, /*relu=*/true);
    std::vector<float> separate = x, fused = x, means(400 * d), fused_means(400 * d);
    standardize(separate, norm);
    native::SegmentMean(native::Rows{separate.data(), n, d, d}, points, team,
                        native::Rows{means.data(), 400, d, d});
    native::StandardizeSegmentMean(native::Rows{fused.data(), n, d, d}, norm, points, team,
                                   native::Rows{fused_means.data(), 400, d, d});
    EXPECT_EQ(separate, fused) << threads << " threads";
    EXPECT_EQ(means, fused_means) << threads << " threads";

    const native::Standardization plain(stats, /*relu=*/false);
    std::vector<float> skip = other, skip_fused = other, sum = x, sum_fused = x;
    standardize(sum, plain);
    standardize(skip, plain);
    native::AddRelu(native::Rows{sum.data(), n, d, d}, native::Rows{skip.data(), n, d, d}, team);
    native::AddRelu(native::Rows{sum_fused.data(), n, d, d},
                    native::Rows{skip_fused.data(), n, d, d}, team, &plain, &plain);
    EXPECT_EQ(sum, sum_fused) << threads << " threads";
    EXPECT_EQ(skip_fused, other);  // y is read, not standardised in place
  }
}

TEST(NativeNetworkTables, ParameterShapesAreLibtorchs) {
  for (const bool geometry : {true, false}) {
    for (const int64_t width : {32, 56}) {
      ModelOptions options;
      options.width = width;
      options.use_view_geometry = geometry;
      const std::vector<ParameterShape> shapes = ParameterShapes(options);
      const auto parameters = DeepAATModel(options)->named_parameters();
      ASSERT_EQ(shapes.size(), parameters.size()) << options.Describe();
      for (size_t i = 0; i < shapes.size(); ++i) {
        EXPECT_EQ(shapes[i].name, parameters[i].key());
        EXPECT_EQ(c10::IntArrayRef(shapes[i].shape), parameters[i].value().sizes())
            << shapes[i].name;
      }
    }
  }
}

// A version-2 file (torch archive) as the previous writer made it.
void SaveVersion2(DeepAATModel model, const std::string& path) {
  torch::serialize::OutputArchive archive;
  const ModelOptions& options = model->options();
  archive.write("format", c10::IValue(std::string("deepaat-weights")));
  archive.write("version", c10::IValue(int64_t{2}));
  archive.write("width", c10::IValue(options.width));
  archive.write("depth", c10::IValue(options.depth));
  archive.write("pe_levels", c10::IValue(options.pe_levels));
  archive.write("embed_width", c10::IValue(options.embed_width));
  archive.write("use_gps", c10::IValue(int64_t{options.use_gps}));
  archive.write("use_descriptors", c10::IValue(int64_t{options.use_descriptors}));
  archive.write("use_view_geometry", c10::IValue(int64_t{options.use_view_geometry}));
  archive.write("descriptor_scale", c10::IValue(1.0 / 128));
  archive.write("train_step", c10::IValue(int64_t{77}));
  std::vector<std::string> names;
  int64_t index = 0;
  for (const auto& parameter : model->named_parameters()) {
    names.push_back(parameter.key());
    archive.write("p" + std::to_string(index++), parameter.value().detach());
  }
  archive.write("parameter_names", c10::IValue(names));
  archive.save_to(path);
}

TEST(NativeNetworkConvert, Version2FileBecomesTheSameNetwork) {
  test::TempDir dir;
  ModelOptions options;
  options.width = 24;
  options.depth = 2;
  torch::manual_seed(5);
  DeepAATModel model(options);
  SaveVersion2(model, dir / "old.pt");
  const test::CommandResult run =
      test::RunCommand(test::DeepaatBinary() + " convert_weights --input_path " + dir / "old.pt" +
                       " --output_path " + dir / "new.weights");
  ASSERT_EQ(run.exit_code, 0) << run.output;
  const WeightsFile converted = ReadWeightsFile(dir / "new.weights");
  EXPECT_TRUE(converted.architecture == options);
  EXPECT_EQ(converted.train_step, 77);
  for (const auto& parameter : model->named_parameters()) {
    const torch::Tensor values = parameter.value().contiguous();
    EXPECT_EQ(
        converted.Tensor(parameter.key()).values,
        std::vector<float>(values.data_ptr<float>(), values.data_ptr<float>() + values.numel()))
        << parameter.key();
  }
  // A version-3 file given to the converter, and a missing one: one line each.
  const test::CommandResult again =
      test::RunCommand(test::DeepaatBinary() + " convert_weights --input_path " +
                       dir / "new.weights" + " --output_path " + dir / "x.weights");
  EXPECT_NE(again.exit_code, 0);
  EXPECT_NE(again.output.find("error: " + dir / "new.weights"), std::string::npos) << again.output;
}

}  // namespace
}  // namespace deepaat
