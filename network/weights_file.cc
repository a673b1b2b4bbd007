#include "network/weights_file.h"

#include <openssl/evp.h>

#include <array>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string_view>

#include "colmap_ext/util/error.h"

namespace deepaat {
namespace {

static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__,
              "the weights file is little-endian; this reader copies it as is");

constexpr char kMagic[8] = {'D', 'E', 'E', 'P', 'A', 'A', 'T', 'W'};
constexpr size_t kPreambleBytes = sizeof(kMagic) + sizeof(uint32_t) + sizeof(uint64_t);
constexpr size_t kDigestBytes = 32;

using Digest = std::array<unsigned char, kDigestBytes>;

Digest Sha256(std::string_view bytes) {
  Digest digest{};
  unsigned int length = 0;
  if (EVP_Digest(bytes.data(), bytes.size(), digest.data(), &length, EVP_sha256(), nullptr) != 1 ||
      length != kDigestBytes) {
    throw Error("SHA-256 failed (OpenSSL)");
  }
  return digest;
}

template <typename T>
T ReadLittleEndian(const std::string& bytes, size_t offset) {
  T value;
  std::memcpy(&value, bytes.data() + offset, sizeof(T));
  return value;
}

template <typename T>
void AppendLittleEndian(T value, std::string* bytes) {
  bytes->append(reinterpret_cast<const char*>(&value), sizeof(T));
}

int64_t NumValues(const std::vector<int64_t>& shape) {
  int64_t n = 1;
  for (const int64_t d : shape) n *= d;
  return n;
}

std::string ReadWholeFile(const std::string& path) {
  if (!std::filesystem::is_regular_file(path)) throw Error(path + ": weights file not found");
  std::ifstream file(path, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(file)), std::istreambuf_iterator<char>());
  if (!file.good() && !file.eof()) throw Error(path + ": cannot read weights file");
  return bytes;
}

// Magic and version: what must hold before the rest can be interpreted.
void CheckPreamble(const std::string& bytes, const std::string& path) {
  if (bytes.size() >= 4 && bytes.compare(0, 4, "PK\x03\x04", 4) == 0) {
    throw Error(path +
                ": a weights file of format version 2 (torch archive); this build reads "
                "version " +
                std::to_string(kWeightsFormatVersion) +
                " (convert it: deepaat convert_weights --input_path " + path +
                " --output_path NEW)");
  }
  if (bytes.size() < sizeof(kMagic) || std::memcmp(bytes.data(), kMagic, sizeof(kMagic)) != 0) {
    throw Error(path + ": not a DeepAAT weights file");
  }
  if (bytes.size() < kPreambleBytes) throw Error(path + ": truncated weights file");
  const uint32_t version = ReadLittleEndian<uint32_t>(bytes, sizeof(kMagic));
  if (version != kWeightsFormatVersion) {
    throw Error(path + ": weights format version " + std::to_string(version) +
                ", this build reads version " + std::to_string(kWeightsFormatVersion));
  }
}

template <typename T>
T HeaderValue(const nlohmann::json& header, const char* key, const std::string& path) {
  try {
    return header.at(key).get<T>();
  } catch (const nlohmann::json::exception&) {
    throw Error(path + ": weights header entry '" + key + "' missing or of the wrong type");
  }
}

}  // namespace

const WeightsTensor& WeightsFile::Tensor(const std::string& name) const {
  const auto it = tensors.find(name);
  if (it == tensors.end()) throw Error("weights: no tensor '" + name + "'");
  return it->second;
}

void CheckWeightsTensors(const WeightsFile& weights, const std::string& path) {
  const std::string architecture = " (architecture " + weights.architecture.Describe() + ")";
  const std::vector<ParameterShape> expected = ParameterShapes(weights.architecture);
  for (const ParameterShape& parameter : expected) {
    const auto it = weights.tensors.find(parameter.name);
    if (it == weights.tensors.end()) {
      throw Error(path + ": weights tensor '" + parameter.name + "' missing" + architecture);
    }
    if (it->second.shape != parameter.shape) {
      throw Error(path + ": weights tensor '" + parameter.name + "' has shape " +
                  ShapeToString(it->second.shape) + ", the architecture expects " +
                  ShapeToString(parameter.shape) + architecture);
    }
    if (static_cast<int64_t>(it->second.values.size()) != NumValues(parameter.shape)) {
      throw Error(path + ": weights tensor '" + parameter.name + "' has " +
                  std::to_string(it->second.values.size()) + " values for shape " +
                  ShapeToString(parameter.shape));
    }
    for (const float value : it->second.values) {
      if (!std::isfinite(value)) {
        throw Error(path + ": weights tensor '" + parameter.name + "' holds NaN or Inf");
      }
    }
  }
  if (weights.tensors.size() != expected.size()) {
    for (const auto& [name, tensor] : weights.tensors) {
      bool known = false;
      for (const ParameterShape& parameter : expected) known = known || parameter.name == name;
      if (!known) throw Error(path + ": unexpected weights tensor '" + name + "'" + architecture);
    }
  }
}

WeightsFile ReadWeightsFile(const std::string& path) {
  const std::string bytes = ReadWholeFile(path);
  CheckPreamble(bytes, path);
  const uint64_t header_bytes = ReadLittleEndian<uint64_t>(bytes, sizeof(kMagic) + 4);
  if (header_bytes > bytes.size() - kPreambleBytes) {
    throw Error(path + ": truncated weights file (" + std::to_string(bytes.size()) +
                " bytes, the header alone needs " + std::to_string(kPreambleBytes + header_bytes) +
                ")");
  }
  // The size the header states is checked first (a truncated file gets its
  // own message); a header that does not parse is left to the checksum.
  const nlohmann::json header = nlohmann::json::parse(
      bytes.begin() + kPreambleBytes, bytes.begin() + kPreambleBytes + header_bytes, nullptr,
      /*allow_exceptions=*/false);
  if (header.is_object() && header.contains("payload_bytes") &&
      header["payload_bytes"].is_number_unsigned()) {
    const uint64_t expected_size =
        kPreambleBytes + header_bytes + header["payload_bytes"].get<uint64_t>() + kDigestBytes;
    if (bytes.size() != expected_size) {
      throw Error(path + ": " + (bytes.size() < expected_size ? "truncated" : "trailing bytes in") +
                  " weights file (" + std::to_string(bytes.size()) + " bytes, its header says " +
                  std::to_string(expected_size) + ")");
    }
  }
  if (bytes.size() < kPreambleBytes + header_bytes + kDigestBytes) {
    throw Error(path + ": truncated weights file");
  }
  const size_t body_bytes = bytes.size() - kDigestBytes;
  const Digest digest = Sha256(std::string_view(bytes.data(), body_bytes));
  if (std::memcmp(digest.data(), bytes.data() + body_bytes, kDigestBytes) != 0) {
    throw Error(path + ": weights file fails its SHA-256 checksum (corrupt)");
  }
  if (!header.is_object()) throw Error(path + ": weights header is not a JSON object");
  const uint64_t payload_start = kPreambleBytes + header_bytes;
  const uint64_t payload_bytes = body_bytes - payload_start;

  WeightsFile weights;
  weights.architecture = ModelOptionsFromJson(
      header.contains("architecture") ? header["architecture"] : nlohmann::json(), path);
  weights.descriptor_scale = HeaderValue<double>(header, "descriptor_scale", path);
  weights.train_step = HeaderValue<int64_t>(header, "train_step", path);
  for (const nlohmann::json& entry : HeaderValue<nlohmann::json>(header, "tensors", path)) {
    const std::string name = HeaderValue<std::string>(entry, "name", path);
    WeightsTensor tensor;
    tensor.shape = HeaderValue<std::vector<int64_t>>(entry, "shape", path);
    const uint64_t offset = HeaderValue<uint64_t>(entry, "offset", path);
    const int64_t count = NumValues(tensor.shape);
    if (count < 0 || offset % sizeof(float) != 0 ||
        offset + count * sizeof(float) > payload_bytes) {
      throw Error(path + ": weights tensor '" + name + "' lies outside the payload");
    }
    tensor.values.resize(count);
    std::memcpy(tensor.values.data(), bytes.data() + payload_start + offset, count * sizeof(float));
    if (!weights.tensors.emplace(name, std::move(tensor)).second) {
      throw Error(path + ": weights tensor '" + name + "' appears twice");
    }
  }
  CheckWeightsTensors(weights, path);
  return weights;
}

void WriteWeightsFile(const WeightsFile& weights, const std::string& path) {
  CheckWeightsTensors(weights, path);
  nlohmann::json tensors = nlohmann::json::array();
  std::string payload;
  for (const ParameterShape& parameter : ParameterShapes(weights.architecture)) {
    const WeightsTensor& tensor = weights.Tensor(parameter.name);
    tensors.push_back(
        {{"name", parameter.name}, {"shape", tensor.shape}, {"offset", payload.size()}});
    payload.append(reinterpret_cast<const char*>(tensor.values.data()),
                   tensor.values.size() * sizeof(float));
  }
  const nlohmann::json header = {{"architecture", ToJson(weights.architecture)},
                                 {"descriptor_scale", weights.descriptor_scale},
                                 {"train_step", weights.train_step},
                                 {"tensors", tensors},
                                 {"payload_bytes", payload.size()}};
  const std::string header_text = header.dump();
  std::string bytes(kMagic, sizeof(kMagic));
  AppendLittleEndian<uint32_t>(kWeightsFormatVersion, &bytes);
  AppendLittleEndian<uint64_t>(header_text.size(), &bytes);
  bytes += header_text;
  bytes += payload;
  const Digest digest = Sha256(bytes);
  bytes.append(reinterpret_cast<const char*>(digest.data()), digest.size());

  const std::string temp = path + ".tmp";
  {
    std::ofstream file(temp, std::ios::binary | std::ios::trunc);
    file.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    if (!file) throw Error(path + ": cannot write weights file");
  }
  std::error_code ec;
  std::filesystem::rename(temp, path, ec);
  if (ec) throw Error(path + ": cannot write weights file (" + ec.message() + ")");
}

}  // namespace deepaat
