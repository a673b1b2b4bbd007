// The weights file: save -> load reproduces the outputs exactly (also via
// the inference API); missing, corrupt, foreign or mismatched files are a
// clear deepaat::Error naming the file.
#include "network/torch_weights.h"

#include <gtest/gtest.h>

#include <fstream>
#include <map>

#include "colmap_ext/util/error.h"
#include "network/tensors.h"
#include "network/torch_inference.h"
#include "tests/network/synthetic.h"
#include "tests/test_util.h"

namespace deepaat {
namespace {

ModelOptions Options(int64_t width) {
  ModelOptions options;
  options.width = width;
  options.depth = 2;
  return options;
}

// Expects `fn` to throw deepaat::Error whose message names `path` and
// contains `what`.
template <typename Fn>
void ExpectError(Fn fn, const std::string& path, const std::string& what) {
  try {
    fn();
    FAIL() << "no error for " << path;
  } catch (const Error& error) {
    const std::string message = error.what();
    EXPECT_NE(message.find(path), std::string::npos) << message;
    EXPECT_NE(message.find(what), std::string::npos) << message;
  }
}

TEST(NetworkWeights, SaveLoadGivesIdenticalOutputs) {
  test::TempDir dir;
  torch::manual_seed(4);
  const TrainingSample sample = test::SyntheticSample(6, 50, 3, 8);
  DeepAATModel model(Options(24));
  const std::string path = dir / "w.pt";
  WeightsMetadata metadata;
  metadata.train_step = 17;
  SaveWeights(model, metadata, path);
  WeightsMetadata loaded_metadata;
  DeepAATModel loaded = LoadWeights(path, &loaded_metadata);
  EXPECT_TRUE(loaded->options() == model->options());
  EXPECT_EQ(loaded_metadata.train_step, 17);
  EXPECT_DOUBLE_EQ(loaded_metadata.descriptor_scale, 1.0 / 128);

  c10::InferenceMode guard;
  const ModelInput input = ToModelInput(sample.input, kDefaultDescriptorScale);
  const ModelOutput a = model->forward(input);
  const ModelOutput b = loaded->forward(input);
  EXPECT_TRUE(torch::equal(a.logits, b.logits));
  EXPECT_TRUE(torch::equal(a.quats, b.quats));
  EXPECT_TRUE(torch::equal(a.offsets, b.offsets));

  // The inference API: sigmoid scores, unit quaternions with w >= 0 matching
  // the rotation matrices, centres = GPS + offset in metres.
  const TorchNetwork network(NetworkOptions{0.5f}, path);
  const ClusterPrediction prediction = network.Predict(sample.input, 1);
  ASSERT_EQ(prediction.inlier_scores.size(), sample.input.NumObservations());
  const torch::Tensor scores = torch::sigmoid(a.logits);
  for (size_t i = 0; i < prediction.inlier_scores.size(); ++i) {
    EXPECT_FLOAT_EQ(prediction.inlier_scores[i], scores[i].item<float>());
  }
  for (size_t m = 0; m < sample.input.NumCameras(); ++m) {
    EXPECT_GE(prediction.qvecs[m][0], 0.0);
    EXPECT_NEAR(prediction.qvecs[m].norm(), 1.0, 1e-9);
    EXPECT_NEAR(std::abs(prediction.qvecs[m].dot(
                    Eigen::Vector4d(a.quats[m][0].item<float>(), a.quats[m][1].item<float>(),
                                    a.quats[m][2].item<float>(), a.quats[m][3].item<float>()))),
                1.0, 1e-5);
    EXPECT_NEAR((prediction.rotations[m].transpose() * prediction.rotations[m] -
                 Eigen::Matrix3d::Identity())
                    .norm(),
                0.0, 1e-9);
    const GpsNormalization& g = sample.input.gps_normalization;
    const Eigen::Vector3d offset(a.offsets[m][0].item<float>(), a.offsets[m][1].item<float>(),
                                 a.offsets[m][2].item<float>());
    EXPECT_NEAR((prediction.centers[m] - (sample.input.gps_enu[m] + g.scale * offset)).norm(), 0.0,
                1e-4);
  }
}

TEST(NetworkWeights, MissingFileIsAnError) {
  test::TempDir dir;
  ExpectError([&] { LoadWeights(dir / "nope.pt"); }, dir / "nope.pt", "not found");
  ExpectError([&] { TorchNetwork(NetworkOptions(), dir / "nope.pt"); }, dir / "nope.pt",
              "not found");
}

TEST(NetworkWeights, CorruptFileIsAnError) {
  test::TempDir dir;
  const std::string garbage = dir / "garbage.pt";
  std::ofstream(garbage) << "this is not a torch archive";
  ExpectError([&] { LoadWeights(garbage); }, garbage, "not a DeepAAT weights file");
  ExpectError([&] { LoadVersion2Weights(garbage); }, garbage, "corrupt");

  // A real weights file cut in half.
  const std::string good = dir / "good.pt";
  SaveWeights(DeepAATModel(Options(16)), WeightsMetadata(), good);
  const std::string bytes = test::ReadFileBytes(good);
  const std::string truncated = dir / "truncated.pt";
  std::ofstream(truncated, std::ios::binary) << bytes.substr(0, bytes.size() / 2);
  ExpectError([&] { LoadWeights(truncated); }, truncated, "truncated");
}

TEST(NetworkWeights, ForeignArchiveIsAnError) {
  test::TempDir dir;
  const std::string path = dir / "foreign.pt";
  torch::serialize::OutputArchive archive;
  archive.write("weight", torch::ones({3}));
  archive.save_to(path);
  ExpectError([&] { LoadVersion2Weights(path); }, path, "not a DeepAAT weights file");
  ExpectError([&] { LoadWeights(path); }, path, "format version 2");

  torch::serialize::OutputArchive future;
  future.write("format", c10::IValue(std::string("deepaat-weights")));
  future.write("version", c10::IValue(int64_t{3}));
  const std::string future_path = dir / "future.pt";
  future.save_to(future_path);
  ExpectError([&] { LoadVersion2Weights(future_path); }, future_path, "version 3");
}

// `deepaat train --init_weights`: every tensor whose name and shape match
// is copied, the others keep the new model's initialisation.
TEST(NetworkWeights, InitializeFromWeightsTakesTheTensorsThatMatch) {
  test::TempDir dir;
  torch::manual_seed(5);
  DeepAATModel source(Options(16));
  const std::string path = dir / "source.weights";
  SaveWeights(source, WeightsMetadata(), path);
  const auto source_parameters = source->named_parameters();

  // The same architecture: all of them, so the same outputs.
  DeepAATModel same(Options(16));
  const WeightsTransfer all = InitializeFromWeights(path, same);
  EXPECT_EQ(all.taken.size(), source_parameters.size());
  EXPECT_TRUE(all.left.empty());
  EXPECT_EQ(all.Describe(), "took " + std::to_string(source_parameters.size()) + " of " +
                                std::to_string(source_parameters.size()) +
                                " tensors, none left at initialisation");
  const TrainingSample sample = test::SyntheticSample(6, 50, 3, 8);
  {
    c10::InferenceMode guard;
    const ModelInput input = ToModelInput(sample.input, kDefaultDescriptorScale);
    EXPECT_TRUE(torch::equal(source->forward(input).logits, same->forward(input).logits));
    EXPECT_TRUE(torch::equal(source->forward(input).quats, same->forward(input).quats));
  }

  // A 6-D rotation head on quaternion weights: only the head's last layer
  // is new, and it keeps its fresh initialisation.
  ModelOptions six_d_options = Options(16);
  six_d_options.rotation_output = RotationOutput::kSixD;
  DeepAATModel six_d(six_d_options);
  std::map<std::string, torch::Tensor> fresh;
  for (const auto& p : six_d->named_parameters()) fresh[p.key()] = p.value().detach().clone();
  const WeightsTransfer partial = InitializeFromWeights(path, six_d);
  EXPECT_EQ(partial.taken.size(), source_parameters.size() - 2);
  ASSERT_EQ(partial.left.size(), 2u);
  EXPECT_EQ(partial.left[0].rfind("rot2.", 0), 0u) << partial.left[0];
  EXPECT_EQ(partial.left[1].rfind("rot2.", 0), 0u) << partial.left[1];
  EXPECT_NE(partial.left[0].find("(file [4"), std::string::npos) << partial.left[0];
  EXPECT_NE(partial.Describe().find("left at initialisation: rot2."), std::string::npos);
  for (const auto& p : six_d->named_parameters()) {
    const bool taken = p.key().rfind("rot2.", 0) != 0;
    EXPECT_TRUE(torch::equal(p.value(), taken ? *source_parameters.find(p.key()) : fresh[p.key()]))
        << p.key();
  }

  // Another width: the tensors whose shapes still match (biases of fixed
  // size, the descriptor embedding) are taken, the rest are named.
  DeepAATModel wider(Options(24));
  const WeightsTransfer some = InitializeFromWeights(path, wider);
  EXPECT_FALSE(some.taken.empty());
  EXPECT_FALSE(some.left.empty());
  EXPECT_EQ(some.taken.size() + some.widened.size() + some.left.size(),
            wider->named_parameters().size());
  for (const std::string& name : some.taken) {
    EXPECT_TRUE(torch::equal(*wider->named_parameters().find(name), *source_parameters.find(name)))
        << name;
  }
}

// An option that appends input channels (the rotation head's camera
// moments): its weight is widened with zero columns, every other tensor is
// taken, so the new model starts as the file's.
TEST(NetworkWeights, InitializeFromWeightsWidensNewInputColumnsWithZeros) {
  test::TempDir dir;
  torch::manual_seed(6);
  DeepAATModel source(Options(16));
  const std::string path = dir / "source.weights";
  SaveWeights(source, WeightsMetadata(), path);
  ModelOptions options = Options(16);
  options.camera_moments = true;
  DeepAATModel moments(options);
  const WeightsTransfer transfer = InitializeFromWeights(path, moments);
  EXPECT_TRUE(transfer.left.empty()) << transfer.Describe();
  ASSERT_EQ(transfer.widened.size(), 1u) << transfer.Describe();
  EXPECT_EQ(transfer.widened[0].rfind("rot1.weight", 0), 0u) << transfer.widened[0];
  EXPECT_NE(transfer.Describe().find("widened, new input columns zero: rot1.weight"),
            std::string::npos)
      << transfer.Describe();
  const torch::Tensor widened = *moments->named_parameters().find("rot1.weight");
  const torch::Tensor original = *source->named_parameters().find("rot1.weight");
  EXPECT_TRUE(torch::equal(widened.narrow(1, 0, original.size(1)), original));
  EXPECT_EQ(widened.narrow(1, original.size(1), 5).abs().max().item<float>(), 0.0f);
  const TrainingSample sample = test::SyntheticSample(6, 50, 3, 8);
  c10::InferenceMode guard;
  const ModelInput input = ToModelInput(sample.input, kDefaultDescriptorScale);
  EXPECT_TRUE(torch::allclose(source->forward(input).quats, moments->forward(input).quats));
  EXPECT_TRUE(torch::equal(source->forward(input).logits, moments->forward(input).logits));
}

TEST(NetworkWeights, InitializeFromABadFileIsAnError) {
  test::TempDir dir;
  DeepAATModel model(Options(16));
  ExpectError([&] { InitializeFromWeights(dir / "nope.weights", model); }, dir / "nope.weights",
              "not found");
  const std::string garbage = dir / "garbage.weights";
  std::ofstream(garbage) << "this is not a weights file";
  ExpectError([&] { InitializeFromWeights(garbage, model); }, garbage,
              "not a DeepAAT weights file");
}

// The version-2 reader of `deepaat convert_weights`.
TEST(NetworkWeights, Version2TensorsNotMatchingTheRecordedArchitectureAreAnError) {
  test::TempDir dir;
  // Header of a width-32 model, tensors of a width-16 one.
  DeepAATModel small(Options(16));
  const ModelOptions claimed = Options(32);
  torch::serialize::OutputArchive archive;
  archive.write("format", c10::IValue(std::string("deepaat-weights")));
  archive.write("version", c10::IValue(int64_t{2}));
  archive.write("width", c10::IValue(claimed.width));
  archive.write("depth", c10::IValue(claimed.depth));
  archive.write("pe_levels", c10::IValue(claimed.pe_levels));
  archive.write("embed_width", c10::IValue(claimed.embed_width));
  archive.write("use_gps", c10::IValue(int64_t{1}));
  archive.write("use_descriptors", c10::IValue(int64_t{1}));
  archive.write("use_view_geometry", c10::IValue(int64_t{1}));
  archive.write("descriptor_scale", c10::IValue(1.0 / 128));
  archive.write("train_step", c10::IValue(int64_t{0}));
  std::vector<std::string> names;
  int64_t index = 0;
  for (const auto& parameter : small->named_parameters()) {
    names.push_back(parameter.key());
    archive.write("p" + std::to_string(index++), parameter.value().detach());
  }
  archive.write("parameter_names", c10::IValue(names));
  const std::string path = dir / "mismatch.pt";
  archive.save_to(path);
  ExpectError([&] { LoadVersion2Weights(path); }, path, "has shape");
}

}  // namespace
}  // namespace deepaat
