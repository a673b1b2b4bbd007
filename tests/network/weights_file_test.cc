// The weights file, format 3 (network/weights_file.h), without torch: a
// write/read round trip keeps every value; a flipped byte anywhere, a
// truncated file, another version, a torch archive of version 2, a missing
// or unexpected tensor, a shape mismatch, NaN and an unknown architecture
// option are each a one-line deepaat::Error naming the file. The bad files
// are built here from the format's description (docs/formats.md), not
// with the writer, so they can say what the writer would refuse to.
#include "network/weights_file.h"

#include <gtest/gtest.h>
#include <openssl/sha.h>

#include <cstring>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <random>

#include "colmap_ext/util/error.h"
#include "tests/test_util.h"

namespace deepaat {
namespace {

WeightsFile RandomWeights(const ModelOptions& architecture, uint64_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> normal;
  WeightsFile weights;
  weights.architecture = architecture;
  weights.train_step = 42;
  for (const ParameterShape& parameter : ParameterShapes(architecture)) {
    WeightsTensor tensor;
    tensor.shape = parameter.shape;
    int64_t n = 1;
    for (const int64_t d : parameter.shape) n *= d;
    for (int64_t i = 0; i < n; ++i) tensor.values.push_back(normal(rng));
    weights.tensors[parameter.name] = std::move(tensor);
  }
  return weights;
}

ModelOptions SmallArchitecture() {
  ModelOptions options;
  options.width = 16;
  options.depth = 2;
  return options;
}

// A file as the format describes it: preamble, header JSON, payload,
// SHA-256 of all before it.
std::string EncodeFile(const nlohmann::json& header, const std::string& payload,
                       uint32_t version = 3) {
  std::string bytes = "DEEPAATW";
  const std::string text = header.dump();
  const uint64_t length = text.size();
  bytes.append(reinterpret_cast<const char*>(&version), 4);
  bytes.append(reinterpret_cast<const char*>(&length), 8);
  bytes += text + payload;
  unsigned char digest[SHA256_DIGEST_LENGTH];
  SHA256(reinterpret_cast<const unsigned char*>(bytes.data()), bytes.size(), digest);
  return bytes + std::string(reinterpret_cast<const char*>(digest), sizeof(digest));
}

// Header and payload of `weights` with `edit` applied to the tensor table
// entries (name, shape) before encoding.
template <typename Edit>
std::string EncodeEdited(const WeightsFile& weights, Edit edit) {
  nlohmann::json tensors = nlohmann::json::array();
  std::string payload;
  for (const auto& [name, tensor] : weights.tensors) {
    nlohmann::json entry = {{"name", name}, {"shape", tensor.shape}, {"offset", payload.size()}};
    if (!edit(entry)) continue;
    tensors.push_back(entry);
    payload.append(reinterpret_cast<const char*>(tensor.values.data()),
                   tensor.values.size() * sizeof(float));
  }
  const nlohmann::json header = {{"architecture", ToJson(weights.architecture)},
                                 {"descriptor_scale", 1.0 / 128},
                                 {"train_step", 0},
                                 {"tensors", tensors},
                                 {"payload_bytes", payload.size()}};
  return EncodeFile(header, payload);
}

// The tensors of `weights` under an `architecture` JSON the writer would
// not write.
std::string EncodeWithArchitecture(const WeightsFile& weights, const nlohmann::json& architecture) {
  std::string payload;
  nlohmann::json tensors = nlohmann::json::array();
  for (const auto& [name, tensor] : weights.tensors) {
    tensors.push_back({{"name", name}, {"shape", tensor.shape}, {"offset", payload.size()}});
    payload.append(reinterpret_cast<const char*>(tensor.values.data()),
                   tensor.values.size() * sizeof(float));
  }
  return EncodeFile({{"architecture", architecture},
                     {"descriptor_scale", 1.0 / 128},
                     {"train_step", 0},
                     {"tensors", tensors},
                     {"payload_bytes", payload.size()}},
                    payload);
}

void WriteBytes(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary).write(bytes.data(), bytes.size());
}

// ReadWeightsFile(path) throws a one-line deepaat::Error naming path and
// containing `what`.
void ExpectRejected(const std::string& path, const std::string& what) {
  try {
    ReadWeightsFile(path);
    FAIL() << "no error for " << path << " (expected '" << what << "')";
  } catch (const Error& error) {
    const std::string message = error.what();
    EXPECT_NE(message.find(path), std::string::npos) << message;
    EXPECT_NE(message.find(what), std::string::npos) << message;
    EXPECT_EQ(message.find('\n'), std::string::npos) << message;
  }
}

TEST(WeightsFile, RoundTripKeepsEveryValue) {
  test::TempDir dir;
  const WeightsFile weights = RandomWeights(SmallArchitecture(), 1);
  WriteWeightsFile(weights, dir / "w.weights");
  const WeightsFile read = ReadWeightsFile(dir / "w.weights");
  EXPECT_TRUE(read.architecture == weights.architecture);
  EXPECT_EQ(read.train_step, 42);
  EXPECT_DOUBLE_EQ(read.descriptor_scale, 1.0 / 128);
  ASSERT_EQ(read.tensors.size(), weights.tensors.size());
  for (const auto& [name, tensor] : weights.tensors) {
    EXPECT_EQ(read.Tensor(name).shape, tensor.shape) << name;
    EXPECT_EQ(read.Tensor(name).values, tensor.values) << name;
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "w.weights.tmp"));
  // The format as described (EncodeFile, tensors in another order) reads
  // back the same.
  WriteBytes(dir / "encoded.weights", EncodeEdited(weights, [](auto&) { return true; }));
  const WeightsFile encoded = ReadWeightsFile(dir / "encoded.weights");
  for (const auto& [name, tensor] : weights.tensors) {
    EXPECT_EQ(encoded.Tensor(name).values, tensor.values) << name;
  }
}

TEST(WeightsFile, EveryFlippedByteIsRejected) {
  test::TempDir dir;
  WriteWeightsFile(RandomWeights(SmallArchitecture(), 2), dir / "good.weights");
  const std::string good = test::ReadFileBytes(dir / "good.weights");
  // 40 random positions past the magic and version (which have their own
  // messages), among them header, payload and digest bytes.
  std::mt19937 rng(7);
  std::vector<size_t> positions = {12, 20, 40, good.size() / 2, good.size() - 40, good.size() - 1};
  while (positions.size() < 40) positions.push_back(12 + rng() % (good.size() - 12));
  const std::string path = dir / "flipped.weights";
  for (const size_t position : positions) {
    std::string bad = good;
    bad[position] = static_cast<char>(bad[position] ^ (1 << (rng() % 8)));
    WriteBytes(path, bad);
    SCOPED_TRACE("byte " + std::to_string(position) + " of " + std::to_string(good.size()));
    EXPECT_THROW(ReadWeightsFile(path), Error);
  }
  // A flip in the payload: the checksum names it.
  std::string bad = good;
  bad[good.size() - 100] ^= 0x10;
  WriteBytes(path, bad);
  ExpectRejected(path, "SHA-256");
}

TEST(WeightsFile, TruncatedWrongVersionAndTorchArchivesAreRejected) {
  test::TempDir dir;
  WriteWeightsFile(RandomWeights(SmallArchitecture(), 3), dir / "good.weights");
  const std::string good = test::ReadFileBytes(dir / "good.weights");
  for (const size_t size : {size_t{5}, size_t{16}, size_t{200}, good.size() / 2, good.size() - 1}) {
    const std::string path = dir / ("truncated" + std::to_string(size));
    WriteBytes(path, good.substr(0, size));
    ExpectRejected(path, size < 8 ? "not a DeepAAT weights file" : "truncated");
  }
  std::string future = good;
  future[8] = 4;
  WriteBytes(dir / "future.weights", future);
  ExpectRejected(dir / "future.weights", "weights format version 4, this build reads version 3");
  WriteBytes(dir / "v2.pt", std::string("PK\x03\x04", 4) + std::string(100, '\0'));
  ExpectRejected(dir / "v2.pt", "convert_weights");
  WriteBytes(dir / "text.weights", "hello, not weights at all");
  ExpectRejected(dir / "text.weights", "not a DeepAAT weights file");
  ExpectRejected(dir / "absent.weights", "not found");
}

TEST(WeightsFile, TensorTableMustMatchTheArchitecture) {
  test::TempDir dir;
  const WeightsFile weights = RandomWeights(SmallArchitecture(), 4);
  const std::string missing = dir / "missing.weights";
  WriteBytes(missing, EncodeEdited(weights, [](nlohmann::json& entry) {
               return entry["name"] != "blocks.1.pel2.c.weight";
             }));
  ExpectRejected(missing, "weights tensor 'blocks.1.pel2.c.weight' missing");

  const std::string shape = dir / "shape.weights";
  WriteBytes(shape, EncodeEdited(weights, [](nlohmann::json& entry) {
               if (entry["name"] == "head1.weight") entry["shape"] = {16, 8};
               return true;
             }));
  ExpectRejected(shape,
                 "weights tensor 'head1.weight' has shape [16, 8], the architecture "
                 "expects [8, 16]");

  WeightsFile extra = weights;
  extra.tensors["blocks.1.skip.weight"] = weights.Tensor("head1.weight");
  const std::string unexpected = dir / "unexpected.weights";
  WriteBytes(unexpected, EncodeEdited(extra, [](auto&) { return true; }));
  ExpectRejected(unexpected, "unexpected weights tensor 'blocks.1.skip.weight'");

  WeightsFile nan = weights;
  nan.tensors["rot2.bias"].values[1] = std::numeric_limits<float>::quiet_NaN();
  const std::string nan_path = dir / "nan.weights";
  WriteBytes(nan_path, EncodeEdited(nan, [](auto&) { return true; }));
  ExpectRejected(nan_path, "'rot2.bias' holds NaN or Inf");
}

TEST(WeightsFile, UnknownArchitectureOptionIsNamed) {
  test::TempDir dir;
  const WeightsFile weights = RandomWeights(SmallArchitecture(), 5);
  nlohmann::json architecture = ToJson(weights.architecture);
  architecture["attention_heads"] = 4;
  const std::string path = dir / "future_architecture.weights";
  WriteBytes(path, EncodeWithArchitecture(weights, architecture));
  ExpectRejected(path, "unsupported architecture option 'attention_heads'");
}

// The rotation head (rotation_output): 6d round-trips with its 6-output
// rot2; files without the key (all files before the option) are the
// quaternion head; an unknown value is a one-line error naming the file.
TEST(WeightsFile, RotationOutputOption) {
  test::TempDir dir;
  ModelOptions six_d = SmallArchitecture();
  six_d.rotation_output = RotationOutput::kSixD;
  EXPECT_FALSE(ToJson(SmallArchitecture()).contains("rotation_output"));
  EXPECT_EQ(ToJson(six_d)["rotation_output"], "6d");
  const WeightsFile weights = RandomWeights(six_d, 7);
  EXPECT_EQ(weights.Tensor("rot2.weight").shape, (std::vector<int64_t>{6, 16}));
  WriteWeightsFile(weights, dir / "six_d.weights");
  EXPECT_TRUE(ReadWeightsFile(dir / "six_d.weights").architecture == six_d);
  EXPECT_FALSE(ReadWeightsFile(dir / "six_d.weights").architecture == SmallArchitecture());
  WriteWeightsFile(RandomWeights(SmallArchitecture(), 8), dir / "quaternion.weights");
  EXPECT_EQ(ReadWeightsFile(dir / "quaternion.weights").architecture.rotation_output,
            RotationOutput::kQuaternion);

  nlohmann::json architecture = ToJson(six_d);
  architecture["rotation_output"] = "euler";
  const std::string path = dir / "euler.weights";
  WriteBytes(path, EncodeWithArchitecture(weights, architecture));
  ExpectRejected(path, "unknown rotation_output 'euler'");
}

TEST(WeightsFile, WriterRefusesTensorsThatDoNotFit) {
  test::TempDir dir;
  WeightsFile weights = RandomWeights(SmallArchitecture(), 6);
  weights.tensors.erase("pos2.bias");
  EXPECT_THROW(WriteWeightsFile(weights, dir / "w.weights"), Error);
  EXPECT_FALSE(std::filesystem::exists(dir / "w.weights"));
}

}  // namespace
}  // namespace deepaat
