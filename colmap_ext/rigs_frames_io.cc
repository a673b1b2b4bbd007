#include "colmap_ext/rigs_frames_io.h"

#include <map>
#include <unordered_map>
#include <vector>

#include "colmap_ext/binary_io.h"
#include "colmap_ext/util/error.h"

namespace deepaat {
namespace {

using binary::Append;
using binary::BinaryReader;

constexpr int32_t kCameraSensor = 0;  // COLMAP's SensorType::CAMERA (src/colmap/util/types.h)

// Which rig holds which camera and which frame which image.
struct Assignment {
  std::map<uint32_t, uint32_t> rig_camera;  // rig id -> camera id
  std::map<uint32_t, size_t> frame_image;   // frame id -> index into model.images
  std::vector<uint32_t> image_rig;          // per index into model.images
};

// The images' own ids if they describe one-camera rigs and one-image frames.
bool AssignGivenIds(const SparseModel& model, Assignment* given) {
  std::unordered_map<uint32_t, uint32_t> camera_rig;
  for (size_t i = 0; i < model.images.size(); ++i) {
    const ModelImage& image = model.images[i];
    if (image.frame_id == 0 || image.rig_id == 0) return false;
    const auto rig = given->rig_camera.emplace(image.rig_id, image.camera_id);
    const auto camera = camera_rig.emplace(image.camera_id, image.rig_id);
    if (rig.first->second != image.camera_id || camera.first->second != image.rig_id ||
        !given->frame_image.emplace(image.frame_id, i).second) {
      return false;
    }
    given->image_rig.push_back(image.rig_id);
  }
  return true;
}

// COLMAP 4's defaults for a model without rigs.bin / frames.bin
// (CreateOneRigPerCamera, CreateFrameForImage in reconstruction_io_binary.cc
// and reconstruction_io_utils.cc at 4.1.1): rig id = camera id, frame id =
// image id.
Assignment AssignRigsAndFrames(const SparseModel& model) {
  Assignment given;
  if (AssignGivenIds(model, &given)) return given;
  Assignment defaults;
  for (const Camera& camera : model.cameras)
    defaults.rig_camera[camera.camera_id] = camera.camera_id;
  for (size_t i = 0; i < model.images.size(); ++i) {
    defaults.frame_image[model.images[i].image_id] = i;
    defaults.image_rig.push_back(model.images[i].camera_id);
  }
  return defaults;
}

// rig_id, sensor count, then the reference sensor (type, id); a one-camera
// rig has no other sensors.
std::map<uint32_t, std::vector<std::pair<int32_t, uint32_t>>> ReadRigSensors(
    const std::string& path) {
  const std::string bytes = binary::ReadWholeFile(path);
  BinaryReader reader(path, bytes);
  std::map<uint32_t, std::vector<std::pair<int32_t, uint32_t>>> rigs;
  const uint64_t num_rigs = reader.ReadCount(8);
  for (uint64_t r = 0; r < num_rigs; ++r) {
    const uint32_t rig_id = reader.Read<uint32_t>();
    std::vector<std::pair<int32_t, uint32_t>>& sensors = rigs[rig_id];
    if (!sensors.empty()) reader.Fail("rig " + std::to_string(rig_id) + " appears twice");
    const uint32_t num_sensors = reader.Read<uint32_t>();
    for (uint32_t s = 0; s < num_sensors; ++s) {
      const int32_t type = reader.Read<int32_t>();
      const uint32_t id = reader.Read<uint32_t>();
      if (s > 0 && reader.Read<uint8_t>() != 0) {  // sensor_from_rig: 4 + 3 doubles
        for (int k = 0; k < 7; ++k) reader.Read<double>();
      }
      sensors.emplace_back(type, id);
    }
  }
  reader.ExpectEnd();
  return rigs;
}

}  // namespace

std::string RigsBinary(const SparseModel& model) {
  const Assignment assignment = AssignRigsAndFrames(model);
  std::string out;
  Append<uint64_t>(&out, assignment.rig_camera.size());
  for (const auto& [rig_id, camera_id] : assignment.rig_camera) {
    Append<uint32_t>(&out, rig_id);
    Append<uint32_t>(&out, 1);  // sensors: the reference camera alone
    Append<int32_t>(&out, kCameraSensor);
    Append<uint32_t>(&out, camera_id);
  }
  return out;
}

std::string FramesBinary(const SparseModel& model) {
  const Assignment assignment = AssignRigsAndFrames(model);
  std::string out;
  Append<uint64_t>(&out, assignment.frame_image.size());
  for (const auto& [frame_id, index] : assignment.frame_image) {
    const ModelImage& image = model.images[index];
    Append<uint32_t>(&out, frame_id);
    Append<uint32_t>(&out, assignment.image_rig[index]);
    // rig_from_world = cam_from_world: the camera is the rig's reference.
    for (int i = 0; i < 4; ++i) Append<double>(&out, image.qvec(i));
    for (int i = 0; i < 3; ++i) Append<double>(&out, image.tvec(i));
    Append<uint32_t>(&out, 1);  // data ids: the image
    Append<int32_t>(&out, kCameraSensor);
    Append<uint32_t>(&out, image.camera_id);
    Append<uint64_t>(&out, image.image_id);
  }
  return out;
}

void ReadRigsAndFramesBinary(const std::string& rigs_path, const std::string& frames_path,
                             SparseModel* model) {
  const auto rigs = ReadRigSensors(rigs_path);
  const std::string bytes = binary::ReadWholeFile(frames_path);
  BinaryReader reader(frames_path, bytes);
  std::unordered_map<uint64_t, ModelImage*> images;
  for (ModelImage& image : model->images) images[image.image_id] = &image;
  const uint64_t num_frames = reader.ReadCount(68);
  for (uint64_t f = 0; f < num_frames; ++f) {
    const uint32_t frame_id = reader.Read<uint32_t>();
    const uint32_t rig_id = reader.Read<uint32_t>();
    const auto rig = rigs.find(rig_id);
    if (rig == rigs.end()) {
      reader.Fail("frame " + std::to_string(frame_id) + " names rig " + std::to_string(rig_id) +
                  ", which " + rigs_path + " lacks");
    }
    for (int k = 0; k < 7; ++k) reader.Read<double>();  // rig_from_world
    const uint32_t num_data = reader.Read<uint32_t>();
    for (uint32_t d = 0; d < num_data; ++d) {
      const int32_t type = reader.Read<int32_t>();
      const uint32_t sensor_id = reader.Read<uint32_t>();
      const uint64_t data_id = reader.Read<uint64_t>();
      if (type != kCameraSensor) continue;
      const auto image = images.find(data_id);
      const std::pair<int32_t, uint32_t> sensor(type, sensor_id);
      bool in_rig = false;
      for (const auto& rig_sensor : rig->second) in_rig = in_rig || rig_sensor == sensor;
      if (image == images.end() || image->second->camera_id != sensor_id || !in_rig) {
        reader.Fail("frame " + std::to_string(frame_id) + " names image " +
                    std::to_string(data_id) + " of camera " + std::to_string(sensor_id) +
                    ", which the model's images or rig " + std::to_string(rig_id) + " lack");
      }
      image->second->frame_id = frame_id;
      image->second->rig_id = rig_id;
    }
  }
  reader.ExpectEnd();
  for (const ModelImage& image : model->images) {
    if (image.frame_id == 0) {
      throw Error(frames_path + ": image " + std::to_string(image.image_id) + " ('" + image.name +
                  "') is in no frame");
    }
  }
  model->rigs_and_frames = true;
}

}  // namespace deepaat
