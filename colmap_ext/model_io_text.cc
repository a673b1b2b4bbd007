#include "colmap_ext/model_io_text.h"

#include <cctype>
#include <cerrno>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "colmap_ext/util/error.h"

namespace deepaat {
namespace {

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

}  // namespace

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
      throw Error(path + ": image " + std::to_string(image.image_id) + " lacks its POINTS2D line");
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

std::string CamerasText(const std::vector<Camera>& cameras) {
  std::ostringstream out = PreciseStream();
  out << "# Camera list with one line of data per camera:\n";
  out << "#   CAMERA_ID, MODEL, WIDTH, HEIGHT, PARAMS[]\n";
  out << "# Number of cameras: " << cameras.size() << "\n";
  for (const Camera& camera : cameras) {
    camera.Validate();
    std::ostringstream line = PreciseStream();
    line << camera.camera_id << " " << CameraModelName(camera.model) << " " << camera.width << " "
         << camera.height << " ";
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

}  // namespace deepaat
