#include "network/architecture.h"

#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "colmap_ext/util/error.h"

namespace deepaat {
namespace {

void AddLinear(const std::string& name, int64_t in, int64_t out,
               std::vector<ParameterShape>* shapes) {
  shapes->push_back({name + ".weight", {out, in}});
  shapes->push_back({name + ".bias", {out}});
}

}  // namespace

std::string ModelOptions::Describe() const {
  std::ostringstream out;
  out << "width=" << width << " depth=" << depth << " pe_levels=" << pe_levels
      << " embed_width=" << embed_width << " use_gps=" << use_gps
      << " use_descriptors=" << use_descriptors << " use_view_geometry=" << use_view_geometry
      << " rotation_output=" << RotationOutputName(rotation_output)
      << " camera_moments=" << camera_moments;
  return out.str();
}

bool ModelOptions::operator==(const ModelOptions& other) const {
  return width == other.width && depth == other.depth && pe_levels == other.pe_levels &&
         embed_width == other.embed_width && use_gps == other.use_gps &&
         use_descriptors == other.use_descriptors && use_view_geometry == other.use_view_geometry &&
         rotation_output == other.rotation_output && camera_moments == other.camera_moments;
}

nlohmann::json ToJson(const ModelOptions& options) {
  nlohmann::json json = {{"width", options.width},
                         {"depth", options.depth},
                         {"pe_levels", options.pe_levels},
                         {"embed_width", options.embed_width},
                         {"use_gps", options.use_gps},
                         {"use_descriptors", options.use_descriptors},
                         {"use_view_geometry", options.use_view_geometry}};
  if (options.rotation_output != RotationOutput::kQuaternion) {
    json["rotation_output"] = RotationOutputName(options.rotation_output);
  }
  if (options.camera_moments) json["camera_moments"] = true;
  return json;
}

ModelOptions ModelOptionsFromJson(const nlohmann::json& json, const std::string& source) {
  if (!json.is_object()) throw Error(source + ": the architecture is not a JSON object");
  ModelOptions options;
  const std::set<std::string> known = {
      "width",         "depth",           "pe_levels",         "embed_width",
      "use_gps",       "use_descriptors", "use_view_geometry", "rotation_output",
      "camera_moments"};
  for (const auto& item : json.items()) {
    if (known.count(item.key()) == 0) {
      throw Error(source + ": unsupported architecture option '" + item.key() +
                  "' (this build knows " + ToJson(options).dump() +
                  " and rotation_output, camera_moments)");
    }
  }
  auto integer = [&](const char* key) {
    if (!json.contains(key) || !json[key].is_number_integer()) {
      throw Error(source + ": architecture option '" + key + "' missing or not an integer");
    }
    return json[key].get<int64_t>();
  };
  auto boolean = [&](const char* key) {
    if (!json.contains(key) || !json[key].is_boolean()) {
      throw Error(source + ": architecture option '" + key + "' missing or not true/false");
    }
    return json[key].get<bool>();
  };
  options.width = integer("width");
  options.depth = integer("depth");
  options.pe_levels = integer("pe_levels");
  options.embed_width = integer("embed_width");
  options.use_gps = boolean("use_gps");
  options.use_descriptors = boolean("use_descriptors");
  options.use_view_geometry = boolean("use_view_geometry");
  if (json.contains("rotation_output")) {
    if (!json["rotation_output"].is_string()) {
      throw Error(source + ": architecture option 'rotation_output' is not a string");
    }
    options.rotation_output =
        RotationOutputFromName(json["rotation_output"].get<std::string>(), source);
  }
  if (json.contains("camera_moments")) options.camera_moments = boolean("camera_moments");
  if (options.camera_moments && !options.use_view_geometry) {
    throw Error(source + ": architecture option 'camera_moments' needs use_view_geometry");
  }
  if (options.width < 2 || options.width > 4096 || options.depth < 1 || options.depth > 64 ||
      options.pe_levels < 0 || options.pe_levels > 16 || options.embed_width < 1 ||
      options.embed_width > 4096) {
    throw Error(source + ": implausible architecture (" + options.Describe() + ")");
  }
  return options;
}

std::vector<ParameterShape> ParameterShapes(const ModelOptions& options) {
  const int64_t w = options.width;
  const int64_t h = w / 2;
  std::vector<ParameterShape> shapes;
  AddLinear("embed_gps", 3 * options.EncodedChannels(), options.embed_width, &shapes);
  AddLinear("embed_des", 128, options.embed_width, &shapes);
  int64_t in = options.InputChannels();
  for (int64_t i = 0; i < options.depth; ++i) {
    const std::string block = "blocks." + std::to_string(i);
    for (const char* term : {"a", "b", "c", "d"}) {
      AddLinear(block + ".pel1." + term, in, w, &shapes);
    }
    for (const char* term : {"a", "b", "c", "d"}) {
      AddLinear(block + ".pel2." + term, w, w, &shapes);
    }
    if (in != w) AddLinear(block + ".skip", in, w, &shapes);
    in = w;
  }
  AddLinear("head1", w, h, &shapes);
  AddLinear("head2", 2 * h, h, &shapes);
  AddLinear("head3", 2 * h, 1, &shapes);
  AddLinear("rot1", options.RotationInputs(), w, &shapes);
  AddLinear("rot2", w, RotationOutputSize(options.rotation_output), &shapes);
  AddLinear("pos_gps", 3, h, &shapes);
  AddLinear("pos1", w + h, w, &shapes);
  AddLinear("pos2", w, 3, &shapes);
  return shapes;
}

std::string ShapeToString(const std::vector<int64_t>& shape) {
  std::string text = "[";
  for (size_t i = 0; i < shape.size(); ++i) text += (i ? ", " : "") + std::to_string(shape[i]);
  return text + "]";
}

}  // namespace deepaat
