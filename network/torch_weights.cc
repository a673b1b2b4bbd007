#include "network/torch_weights.h"

#include <filesystem>
#include <vector>

#include "colmap_ext/util/error.h"

namespace deepaat {
namespace {

const char kFormatTag[] = "deepaat-weights";
constexpr int64_t kVersion2 = 2;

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

WeightsFile ToWeightsFile(DeepAATModel model, const WeightsMetadata& metadata) {
  WeightsFile weights;
  weights.architecture = model->options();
  weights.descriptor_scale = metadata.descriptor_scale;
  weights.train_step = metadata.train_step;
  for (const auto& parameter : model->named_parameters()) {
    const torch::Tensor values = parameter.value().detach().to(torch::kFloat32).contiguous();
    WeightsTensor tensor;
    tensor.shape.assign(values.sizes().begin(), values.sizes().end());
    tensor.values.assign(values.data_ptr<float>(), values.data_ptr<float>() + values.numel());
    weights.tensors.emplace(parameter.key(), std::move(tensor));
  }
  return weights;
}

void SaveWeights(DeepAATModel model, const WeightsMetadata& metadata, const std::string& path) {
  WriteWeightsFile(ToWeightsFile(model, metadata), path);
}

namespace {

// A [out, in] weight of the model with the file's `out` rows and more
// than its `in` columns.
bool OnlyGainsInputColumns(c10::IntArrayRef model_shape, const std::vector<int64_t>& file_shape) {
  return model_shape.size() == 2 && file_shape.size() == 2 && model_shape[0] == file_shape[0] &&
         model_shape[1] > file_shape[1];
}

// Copies every tensor of `weights` whose name and shape match a parameter
// of `model` (with `widen`, also those that only gain input columns); the
// others are listed in `left`, with why.
WeightsTransfer CopyMatchingTensors(const WeightsFile& weights, DeepAATModel model, bool widen) {
  WeightsTransfer transfer;
  torch::NoGradGuard no_grad;
  for (auto& parameter : model->named_parameters()) {
    const auto it = weights.tensors.find(parameter.key());
    const c10::IntArrayRef shape = parameter.value().sizes();
    if (it == weights.tensors.end()) {
      transfer.left.push_back(parameter.key() + " (not in the file)");
    } else if (widen && OnlyGainsInputColumns(shape, it->second.shape)) {
      const std::vector<int64_t>& file_shape = it->second.shape;
      parameter.value().zero_();
      parameter.value()
          .narrow(1, 0, file_shape[1])
          .copy_(torch::from_blob(const_cast<float*>(it->second.values.data()), file_shape,
                                  torch::kFloat32));
      transfer.widened.push_back(parameter.key() + " (" + c10::str(c10::IntArrayRef(file_shape)) +
                                 " -> " + c10::str(shape) + ")");
    } else if (!(shape == c10::IntArrayRef(it->second.shape))) {
      transfer.left.push_back(parameter.key() + " (file " +
                              c10::str(c10::IntArrayRef(it->second.shape)) + ", model " +
                              c10::str(shape) + ")");
    } else {
      parameter.value().copy_(
          torch::from_blob(const_cast<float*>(it->second.values.data()), shape, torch::kFloat32));
      transfer.taken.push_back(parameter.key());
    }
  }
  return transfer;
}

}  // namespace

DeepAATModel LoadWeights(const std::string& path, WeightsMetadata* metadata) {
  const WeightsFile weights = ReadWeightsFile(path);
  DeepAATModel model(weights.architecture);
  // ReadWeightsFile checked names and shapes against ParameterShapes; a
  // model that registers others is this build's bug, said as such.
  const WeightsTransfer transfer = CopyMatchingTensors(weights, model, /*widen=*/false);
  if (!transfer.left.empty()) {
    throw Error(path + ": the libtorch model's parameter " + transfer.left.front() +
                " is not in ParameterShapes (architecture.cc)");
  }
  if (metadata != nullptr) *metadata = {weights.descriptor_scale, weights.train_step};
  return model;
}

std::string WeightsTransfer::Describe() const {
  std::string line = "took " + std::to_string(taken.size()) + " of " +
                     std::to_string(taken.size() + widened.size() + left.size()) + " tensors";
  for (size_t i = 0; i < widened.size(); ++i) {
    line += (i == 0 ? "; widened, new input columns zero: " : ", ") + widened[i];
  }
  if (left.empty()) return line + ", none left at initialisation";
  line += "; left at initialisation:";
  for (size_t i = 0; i < left.size(); ++i) line += (i == 0 ? " " : ", ") + left[i];
  return line;
}

WeightsTransfer InitializeFromWeights(const std::string& path, DeepAATModel model) {
  return CopyMatchingTensors(ReadWeightsFile(path), model, /*widen=*/true);
}

DeepAATModel LoadVersion2Weights(const std::string& path, WeightsMetadata* metadata) {
  if (!std::filesystem::is_regular_file(path)) throw Error(path + ": weights file not found");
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
  if (version != kVersion2) {
    throw Error(path + ": torch-archive weights of version " + std::to_string(version) +
                ", the converter reads version 2");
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
    if (!name.isString())
      throw Error(path + ": weights entry 'parameter_names' is not a list of names");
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
    if (!value.isTensor())
      throw Error(path + ": weights entry for '" + names[i] + "' is not a tensor");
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
