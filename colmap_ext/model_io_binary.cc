#include "colmap_ext/model_io_binary.h"

#include "colmap_ext/binary_io.h"

namespace deepaat {

using binary::Append;
using binary::BinaryReader;
using binary::ReadWholeFile;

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

}  // namespace deepaat
