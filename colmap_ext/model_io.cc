#include "colmap_ext/model_io.h"

#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "colmap_ext/binary_io.h"
#include "colmap_ext/error.h"
#include "colmap_ext/rigs_frames_io.h"

namespace deepaat {
namespace {

namespace fs = std::filesystem;
using binary::Append;
using binary::BinaryReader;

using binary::ReadWholeFile;
using binary::WriteWholeFile;

std::vector<Camera> ReadCamerasBinary(const std::string& path) {
  const std::string bytes = ReadWholeFile(path);
  BinaryReader reader(path, bytes);
  std::vector<Camera> cameras(reader.ReadCount(24));
  for (Camera& camera : cameras) {
    camera.camera_id = reader.Read<uint32_t>();
    const int model_id = reader.Read<int32_t>();
    if (!IsSupportedCameraModel(model_id)) {
      reader.Fail("camera " + std::to_string(camera.camera_id) + " has unsupported model id " +
                  std::to_string(model_id));
    }
    camera.model = CameraModelFromId(model_id);
    camera.width = reader.Read<uint64_t>();
    camera.height = reader.Read<uint64_t>();
    camera.params.resize(CameraModelNumParams(camera.model));
    for (double& param : camera.params) param = reader.Read<double>();
  }
  reader.ExpectEnd();
  return cameras;
}

std::vector<ModelImage> ReadImagesBinary(const std::string& path) {
  const std::string bytes = ReadWholeFile(path);
  BinaryReader reader(path, bytes);
  std::vector<ModelImage> images(reader.ReadCount(64));
  for (ModelImage& image : images) {
    image.image_id = reader.Read<uint32_t>();
    for (int i = 0; i < 4; ++i) image.qvec(i) = reader.Read<double>();
    for (int i = 0; i < 3; ++i) image.tvec(i) = reader.Read<double>();
    image.camera_id = reader.Read<uint32_t>();
    image.name = reader.ReadString();
    image.points2D.resize(reader.ReadCount(24));
    for (ModelPoint2D& point : image.points2D) {
      point.xy(0) = reader.Read<double>();
      point.xy(1) = reader.Read<double>();
      point.point3D_id = reader.Read<uint64_t>();
    }
  }
  reader.ExpectEnd();
  return images;
}

std::vector<ModelPoint3D> ReadPoints3DBinary(const std::string& path) {
  const std::string bytes = ReadWholeFile(path);
  BinaryReader reader(path, bytes);
  std::vector<ModelPoint3D> points(reader.ReadCount(51));
  for (ModelPoint3D& point : points) {
    point.point3D_id = reader.Read<uint64_t>();
    for (int i = 0; i < 3; ++i) point.xyz(i) = reader.Read<double>();
    for (int i = 0; i < 3; ++i) point.rgb(i) = reader.Read<uint8_t>();
    point.error = reader.Read<double>();
    point.track.resize(reader.ReadCount(8));
    for (TrackElement& element : point.track) {
      element.image_id = reader.Read<uint32_t>();
      element.point2D_idx = reader.Read<uint32_t>();
    }
  }
  reader.ExpectEnd();
  return points;
}

std::string CamerasBinary(const std::vector<Camera>& cameras) {
  std::string out;
  Append<uint64_t>(&out, cameras.size());
  for (const Camera& camera : cameras) {
    camera.Validate();
    Append<uint32_t>(&out, camera.camera_id);
    Append<int32_t>(&out, static_cast<int32_t>(camera.model));
    Append<uint64_t>(&out, camera.width);
    Append<uint64_t>(&out, camera.height);
    for (const double param : camera.params) Append<double>(&out, param);
  }
  return out;
}

std::string ImagesBinary(const std::vector<ModelImage>& images) {
  std::string out;
  Append<uint64_t>(&out, images.size());
  for (const ModelImage& image : images) {
    Append<uint32_t>(&out, image.image_id);
    for (int i = 0; i < 4; ++i) Append<double>(&out, image.qvec(i));
    for (int i = 0; i < 3; ++i) Append<double>(&out, image.tvec(i));
    Append<uint32_t>(&out, image.camera_id);
    out.append(image.name);
    out.push_back('\0');
    Append<uint64_t>(&out, image.points2D.size());
    for (const ModelPoint2D& point : image.points2D) {
      Append<double>(&out, point.xy(0));
      Append<double>(&out, point.xy(1));
      Append<uint64_t>(&out, point.point3D_id);
    }
  }
  return out;
}

std::string Points3DBinary(const std::vector<ModelPoint3D>& points) {
  std::string out;
  Append<uint64_t>(&out, points.size());
  for (const ModelPoint3D& point : points) {
    Append<uint64_t>(&out, point.point3D_id);
    for (int i = 0; i < 3; ++i) Append<double>(&out, point.xyz(i));
    for (int i = 0; i < 3; ++i) Append<uint8_t>(&out, point.rgb(i));
    Append<double>(&out, point.error);
    Append<uint64_t>(&out, point.track.size());
    for (const TrackElement& element : point.track) {
      Append<uint32_t>(&out, element.image_id);
      Append<uint32_t>(&out, element.point2D_idx);
    }
  }
  return out;
}

// ---------------------------------------------------------------- text

// Whitespace-separated tokens of one line, parsed strictly.
class LineTokens {
 public:
  LineTokens(const std::string& path, size_t line_number, const std::string& line)
      : path_(path), line_number_(line_number), line_(line) {}

  bool AtEnd() {
    SkipSpaces();
    return pos_ >= line_.size();
  }
  std::string Next() {
    SkipSpaces();
    if (pos_ >= line_.size()) Fail("missing value");
    const size_t start = pos_;
    while (pos_ < line_.size() && !std::isspace(static_cast<unsigned char>(line_[pos_]))) ++pos_;
    return line_.substr(start, pos_ - start);
  }
  double NextDouble() {
    const std::string token = Next();
    char* end = nullptr;
    errno = 0;
    const double value = std::strtod(token.c_str(), &end);
    if (end == token.c_str() || *end != '\0') Fail("not a number: '" + token + "'");
    return value;
  }
  int64_t NextInt() {
    const std::string token = Next();
    char* end = nullptr;
    const long long value = std::strtoll(token.c_str(), &end, 10);
    if (end == token.c_str() || *end != '\0') Fail("not an integer: '" + token + "'");
    return value;
  }
  uint64_t NextUInt() {
    const std::string token = Next();
    char* end = nullptr;
    const unsigned long long value = std::strtoull(token.c_str(), &end, 10);
    if (end == token.c_str() || *end != '\0' || token[0] == '-') {
      Fail("not an unsigned integer: '" + token + "'");
    }
    return value;
  }
  [[noreturn]] void Fail(const std::string& what) const {
    throw Error(path_ + ":" + std::to_string(line_number_) + ": " + what);
  }

 private:
  void SkipSpaces() {
    while (pos_ < line_.size() && std::isspace(static_cast<unsigned char>(line_[pos_]))) ++pos_;
  }

  const std::string& path_;
  size_t line_number_;
  const std::string& line_;
  size_t pos_ = 0;
};

// Lines of a COLMAP text file; comment and blank lines are skipped by
// NextDataLine, but NextLine returns the very next line (the POINTS2D line
// of images.txt may be empty).
class TextFile {
 public:
  explicit TextFile(const std::string& path) : path_(path), file_(path) {
    if (!file_) throw Error(path + ": cannot open model file");
  }
  bool NextLine(std::string* line) {
    if (!std::getline(file_, *line)) return false;
    ++line_number_;
    while (!line->empty() && (line->back() == '\r' || line->back() == ' ')) line->pop_back();
    return true;
  }
  bool NextDataLine(std::string* line) {
    while (NextLine(line)) {
      const size_t first = line->find_first_not_of(" \t");
      if (first != std::string::npos && (*line)[first] != '#') return true;
    }
    return false;
  }
  const std::string& path() const { return path_; }
  size_t line_number() const { return line_number_; }

 private:
  std::string path_;
  std::ifstream file_;
  size_t line_number_ = 0;
};

std::vector<Camera> ReadCamerasText(const std::string& path) {
  TextFile file(path);
  std::vector<Camera> cameras;
  std::string line;
  while (file.NextDataLine(&line)) {
    LineTokens tokens(path, file.line_number(), line);
    Camera camera;
    camera.camera_id = static_cast<uint32_t>(tokens.NextUInt());
    const std::string model_name = tokens.Next();
    try {
      camera.model = CameraModelFromName(model_name);
    } catch (const Error& error) {
      tokens.Fail(error.what());
    }
    camera.width = tokens.NextUInt();
    camera.height = tokens.NextUInt();
    camera.params.resize(CameraModelNumParams(camera.model));
    for (double& param : camera.params) param = tokens.NextDouble();
    if (!tokens.AtEnd()) tokens.Fail("too many camera parameters");
    cameras.push_back(std::move(camera));
  }
  return cameras;
}

std::vector<ModelImage> ReadImagesText(const std::string& path) {
  TextFile file(path);
  std::vector<ModelImage> images;
  std::string line;
  while (file.NextDataLine(&line)) {
    LineTokens tokens(path, file.line_number(), line);
    ModelImage image;
    image.image_id = static_cast<uint32_t>(tokens.NextUInt());
    for (int i = 0; i < 4; ++i) image.qvec(i) = tokens.NextDouble();
    for (int i = 0; i < 3; ++i) image.tvec(i) = tokens.NextDouble();
    image.camera_id = static_cast<uint32_t>(tokens.NextUInt());
    image.name = tokens.Next();
    if (!tokens.AtEnd()) tokens.Fail("unexpected text after the image name");
    if (!file.NextLine(&line)) {
      throw Error(path + ": image " + std::to_string(image.image_id) +
                  " lacks its POINTS2D line");
    }
    LineTokens points(path, file.line_number(), line);
    while (!points.AtEnd()) {
      ModelPoint2D point;
      point.xy(0) = points.NextDouble();
      point.xy(1) = points.NextDouble();
      const int64_t point3D_id = points.NextInt();
      point.point3D_id = point3D_id == -1 ? kInvalidPoint3DId : static_cast<uint64_t>(point3D_id);
      image.points2D.push_back(point);
    }
    images.push_back(std::move(image));
  }
  return images;
}

std::vector<ModelPoint3D> ReadPoints3DText(const std::string& path) {
  TextFile file(path);
  std::vector<ModelPoint3D> points;
  std::string line;
  while (file.NextDataLine(&line)) {
    LineTokens tokens(path, file.line_number(), line);
    ModelPoint3D point;
    point.point3D_id = tokens.NextUInt();
    for (int i = 0; i < 3; ++i) point.xyz(i) = tokens.NextDouble();
    for (int i = 0; i < 3; ++i) {
      const uint64_t channel = tokens.NextUInt();
      if (channel > 255) tokens.Fail("colour value above 255");
      point.rgb(i) = static_cast<uint8_t>(channel);
    }
    point.error = tokens.NextDouble();
    while (!tokens.AtEnd()) {
      TrackElement element;
      element.image_id = static_cast<uint32_t>(tokens.NextUInt());
      element.point2D_idx = static_cast<uint32_t>(tokens.NextUInt());
      point.track.push_back(element);
    }
    points.push_back(std::move(point));
  }
  return points;
}

// COLMAP 3.8's Reconstruction::Write*Text: streams with precision 17 and
// lists ending in a space that is then cut off. Mirrored exactly so that
// the files are byte-identical.
std::ostringstream PreciseStream() {
  std::ostringstream stream;
  stream.precision(17);
  return stream;
}

std::string WithoutLastChar(const std::string& text) {
  return text.empty() ? text : text.substr(0, text.size() - 1);
}

std::string CamerasText(const std::vector<Camera>& cameras) {
  std::ostringstream out = PreciseStream();
  out << "# Camera list with one line of data per camera:\n";
  out << "#   CAMERA_ID, MODEL, WIDTH, HEIGHT, PARAMS[]\n";
  out << "# Number of cameras: " << cameras.size() << "\n";
  for (const Camera& camera : cameras) {
    camera.Validate();
    std::ostringstream line = PreciseStream();
    line << camera.camera_id << " " << CameraModelName(camera.model) << " " << camera.width
         << " " << camera.height << " ";
    for (const double param : camera.params) line << param << " ";
    out << WithoutLastChar(line.str()) << "\n";
  }
  return out.str();
}

std::string ImagesText(const SparseModel& model) {
  const double mean_observations =
      model.images.empty() ? 0.0
                           : model.NumObservations() / static_cast<double>(model.images.size());
  std::ostringstream out = PreciseStream();
  out << "# Image list with two lines of data per image:\n";
  out << "#   IMAGE_ID, QW, QX, QY, QZ, TX, TY, TZ, CAMERA_ID, NAME\n";
  out << "#   POINTS2D[] as (X, Y, POINT3D_ID)\n";
  out << "# Number of images: " << model.images.size()
      << ", mean observations per image: " << mean_observations << "\n";
  for (const ModelImage& image : model.images) {
    std::ostringstream line = PreciseStream();
    line << image.image_id << " ";
    for (int i = 0; i < 4; ++i) line << image.qvec(i) << " ";
    for (int i = 0; i < 3; ++i) line << image.tvec(i) << " ";
    line << image.camera_id << " " << image.name;
    out << line.str() << "\n";
    std::ostringstream points = PreciseStream();
    for (const ModelPoint2D& point : image.points2D) {
      points << point.xy(0) << " " << point.xy(1) << " ";
      if (point.point3D_id == kInvalidPoint3DId) {
        points << -1 << " ";
      } else {
        points << point.point3D_id << " ";
      }
    }
    out << WithoutLastChar(points.str()) << "\n";
  }
  return out.str();
}

std::string Points3DText(const SparseModel& model) {
  std::ostringstream out = PreciseStream();
  out << "# 3D point list with one line of data per point:\n";
  out << "#   POINT3D_ID, X, Y, Z, R, G, B, ERROR, TRACK[] as (IMAGE_ID, POINT2D_IDX)\n";
  out << "# Number of points: " << model.points3D.size()
      << ", mean track length: " << model.MeanTrackLength() << "\n";
  for (const ModelPoint3D& point : model.points3D) {
    out << point.point3D_id << " " << point.xyz(0) << " " << point.xyz(1) << " " << point.xyz(2)
        << " " << static_cast<int>(point.rgb(0)) << " " << static_cast<int>(point.rgb(1)) << " "
        << static_cast<int>(point.rgb(2)) << " " << point.error << " ";
    std::ostringstream track = PreciseStream();
    for (const TrackElement& element : point.track) {
      track << element.image_id << " " << element.point2D_idx << " ";
    }
    out << WithoutLastChar(track.str()) << "\n";
  }
  return out.str();
}

bool AllExist(const fs::path& dir, const std::string& extension) {
  for (const char* name : {"cameras", "images", "points3D"}) {
    if (!fs::exists(dir / (name + extension))) return false;
  }
  return true;
}

}  // namespace

SparseModel ReadModel(const std::string& dir) {
  const fs::path root(dir);
  if (!fs::is_directory(root)) throw Error(dir + ": model folder not found");
  SparseModel model;
  if (AllExist(root, ".bin")) {
    model.cameras = ReadCamerasBinary((root / "cameras.bin").string());
    model.images = ReadImagesBinary((root / "images.bin").string());
    model.points3D = ReadPoints3DBinary((root / "points3D.bin").string());
    const bool has_rigs = fs::exists(root / "rigs.bin"), has_frames = fs::exists(root / "frames.bin");
    if (has_rigs != has_frames) {
      throw Error(dir + ": " + (has_rigs ? "rigs.bin without frames.bin" : "frames.bin without rigs.bin") +
                  " (COLMAP 4 writes both)");
    }
    if (has_rigs) {
      ReadRigsAndFramesBinary((root / "rigs.bin").string(), (root / "frames.bin").string(),
                              &model);
    }
  } else if (AllExist(root, ".txt")) {
    model.cameras = ReadCamerasText((root / "cameras.txt").string());
    model.images = ReadImagesText((root / "images.txt").string());
    model.points3D = ReadPoints3DText((root / "points3D.txt").string());
  } else {
    throw Error(dir + ": no COLMAP model (cameras, images, points3D .bin or .txt) in folder");
  }
  model.RebuildIndex();
  return model;
}

ModelFormat ParseModelFormat(const std::string& name) {
  std::string upper = name;
  std::transform(upper.begin(), upper.end(), upper.begin(),
                 [](unsigned char c) { return static_cast<char>(std::toupper(c)); });
  if (upper == "BIN") return ModelFormat::kBinary;
  if (upper == "TXT") return ModelFormat::kText;
  throw Error("unknown model format '" + name + "' (expected BIN or TXT)");
}

void WriteModel(const SparseModel& model, const std::string& dir, ModelFormat format) {
  const fs::path root(dir);
  if (!fs::is_directory(root)) throw Error(dir + ": output folder does not exist");
  if (format == ModelFormat::kBinary) {
    WriteWholeFile((root / "cameras.bin").string(), CamerasBinary(model.cameras));
    WriteWholeFile((root / "images.bin").string(), ImagesBinary(model.images));
    WriteWholeFile((root / "points3D.bin").string(), Points3DBinary(model.points3D));
    if (model.rigs_and_frames) {
      WriteWholeFile((root / "rigs.bin").string(), RigsBinary(model));
      WriteWholeFile((root / "frames.bin").string(), FramesBinary(model));
    }
  } else {
    WriteWholeFile((root / "cameras.txt").string(), CamerasText(model.cameras));
    WriteWholeFile((root / "images.txt").string(), ImagesText(model));
    WriteWholeFile((root / "points3D.txt").string(), Points3DText(model));
  }
}

void WriteModelAtomically(const SparseModel& model, const std::string& dir, ModelFormat format) {
  const fs::path target = fs::path(dir).lexically_normal();
  std::error_code ec;
  if (fs::exists(target, ec)) throw Error(dir + ": already exists; not overwriting a model");
  const fs::path parent = target.has_parent_path() ? target.parent_path() : fs::path(".");
  fs::create_directories(parent, ec);
  const fs::path temp =
      parent / ("." + target.filename().string() + ".partial-" + std::to_string(getpid()));
  fs::remove_all(temp, ec);
  if (!fs::create_directory(temp, ec)) {
    throw Error(temp.string() + ": cannot create temporary model folder: " + ec.message());
  }
  try {
    WriteModel(model, temp.string(), format);
    fs::rename(temp, target);
  } catch (const fs::filesystem_error& error) {
    fs::remove_all(temp, ec);
    throw Error(dir + ": cannot move the finished model into place: " + error.what());
  } catch (...) {
    fs::remove_all(temp, ec);
    throw;
  }
}

}  // namespace deepaat
