#include "network/weights.h"

#include <filesystem>
#include <vector>

#include "colmap_ext/error.h"
#include "network/pose_network.h"

namespace deepaat {
namespace {

const char kFormatTag[] = "deepaat-weights";

c10::IValue ReadValue(torch::serialize::InputArchive& archive, const std::string& key,
                      const std::string& path) {
  c10::IValue value;
  if (!archive.try_read(key, value)) {
    throw Error(path + ": not a DeepAAT weights file of this version (missing '" + key + "')");
  }
  return value;
}

int64_t ReadInt(torch::serialize::InputArchive& archive, const std::string& key,
                const std::string& path) {
  const c10::IValue value = ReadValue(archive, key, path);
  if (!value.isInt()) throw Error(path + ": weights entry '" + key + "' is not an integer");
  return value.toInt();
}

}  // namespace

void SaveWeights(DeepAATModel model, const WeightsMetadata& metadata, const std::string& path) {
  torch::serialize::OutputArchive archive;
  const ModelOptions& options = model->options();
  archive.write("format", c10::IValue(std::string(kFormatTag)));
  archive.write("version", c10::IValue(kWeightsFormatVersion));
  archive.write("width", c10::IValue(options.width));
  archive.write("depth", c10::IValue(options.depth));
  archive.write("pe_levels", c10::IValue(options.pe_levels));
  archive.write("embed_width", c10::IValue(options.embed_width));
  archive.write("use_gps", c10::IValue(static_cast<int64_t>(options.use_gps)));
  archive.write("use_descriptors", c10::IValue(static_cast<int64_t>(options.use_descriptors)));
  archive.write("use_view_geometry",
                c10::IValue(static_cast<int64_t>(options.use_view_geometry)));
  archive.write("descriptor_scale", c10::IValue(metadata.descriptor_scale));
  archive.write("train_step", c10::IValue(metadata.train_step));
  std::vector<std::string> names;
  int64_t index = 0;
  for (const auto& parameter : model->named_parameters()) {
    names.push_back(parameter.key());
    archive.write("p" + std::to_string(index++), parameter.value().detach().clone());
  }
  archive.write("parameter_names", c10::IValue(names));
  const std::string temp = path + ".tmp";
  try {
    archive.save_to(temp);
  } catch (const c10::Error& error) {
    throw Error(path + ": cannot write weights file");
  }
  std::error_code ec;
  std::filesystem::rename(temp, path, ec);
  if (ec) throw Error(path + ": cannot write weights file (" + ec.message() + ")");
}

DeepAATModel LoadWeights(const std::string& path, WeightsMetadata* metadata) {
  CheckWeightsArchive(path);
  torch::serialize::InputArchive archive;
  try {
    archive.load_from(path);
  } catch (const c10::Error&) {
    throw Error(path + ": corrupt or not a torch archive (cannot read weights)");
  }
  const c10::IValue format = ReadValue(archive, "format", path);
  if (!format.isString() || format.toStringRef() != kFormatTag) {
    throw Error(path + ": not a DeepAAT weights file");
  }
  const int64_t version = ReadInt(archive, "version", path);
  if (version != kWeightsFormatVersion) {
    throw Error(path + ": weights format version " + std::to_string(version) +
                ", this build reads version " + std::to_string(kWeightsFormatVersion));
  }
  ModelOptions options;
  options.width = ReadInt(archive, "width", path);
  options.depth = ReadInt(archive, "depth", path);
  options.pe_levels = ReadInt(archive, "pe_levels", path);
  options.embed_width = ReadInt(archive, "embed_width", path);
  options.use_gps = ReadInt(archive, "use_gps", path) != 0;
  options.use_descriptors = ReadInt(archive, "use_descriptors", path) != 0;
  options.use_view_geometry = ReadInt(archive, "use_view_geometry", path) != 0;
  if (options.width < 2 || options.width > 4096 || options.depth < 1 || options.depth > 64 ||
      options.pe_levels < 0 || options.pe_levels > 16 || options.embed_width < 1 ||
      options.embed_width > 4096) {
    throw Error(path + ": implausible architecture in weights file (" + options.Describe() + ")");
  }
  WeightsMetadata read_metadata;
  const c10::IValue scale = ReadValue(archive, "descriptor_scale", path);
  if (!scale.isDouble()) throw Error(path + ": weights entry 'descriptor_scale' is not a number");
  read_metadata.descriptor_scale = scale.toDouble();
  read_metadata.train_step = ReadInt(archive, "train_step", path);

  const c10::IValue names_value = ReadValue(archive, "parameter_names", path);
  if (!names_value.isList()) throw Error(path + ": weights entry 'parameter_names' is not a list");
  std::vector<std::string> names;
  for (const c10::IValue& name : names_value.toListRef()) {
    if (!name.isString()) throw Error(path + ": weights entry 'parameter_names' is not a list of names");
    names.push_back(name.toStringRef());
  }

  DeepAATModel model(options);
  auto parameters = model->named_parameters();
  if (names.size() != parameters.size()) {
    throw Error(path + ": weights hold " + std::to_string(names.size()) +
                " tensors, the architecture (" + options.Describe() + ") has " +
                std::to_string(parameters.size()));
  }
  torch::NoGradGuard no_grad;
  for (size_t i = 0; i < names.size(); ++i) {
    torch::Tensor* target = parameters.find(names[i]);
    if (target == nullptr) throw Error(path + ": unexpected weights tensor '" + names[i] + "'");
    const c10::IValue value = ReadValue(archive, "p" + std::to_string(i), path);
    if (!value.isTensor()) throw Error(path + ": weights entry for '" + names[i] + "' is not a tensor");
    const torch::Tensor tensor = value.toTensor();
    if (tensor.sizes() != target->sizes() || tensor.scalar_type() != target->scalar_type()) {
      throw Error(path + ": weights tensor '" + names[i] + "' has shape " +
                  c10::str(tensor.sizes()) + ", the architecture expects " +
                  c10::str(target->sizes()));
    }
    if (!torch::isfinite(tensor).all().item<bool>()) {
      throw Error(path + ": weights tensor '" + names[i] + "' holds NaN or Inf");
    }
    target->copy_(tensor);
  }
  if (metadata != nullptr) *metadata = read_metadata;
  return model;
}

}  // namespace deepaat
