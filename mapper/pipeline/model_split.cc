#include "mapper/pipeline/model_split.h"

#include <algorithm>
#include <unordered_map>
#include <unordered_set>

namespace deepaat {

std::vector<Reconstruction> SplitModel(const Reconstruction& model,
                                       const std::vector<std::vector<uint32_t>>& image_id_groups,
                                       size_t min_num_images) {
  std::unordered_map<uint32_t, size_t> group_of;
  for (size_t g = 0; g < image_id_groups.size(); ++g) {
    for (uint32_t id : image_id_groups[g]) group_of[id] = g;
  }
  std::vector<Reconstruction> parts(image_id_groups.size());
  std::vector<std::unordered_set<uint32_t>> camera_ids(parts.size());
  for (const Image& image : model.images) {
    const auto it = group_of.find(image.image_id);
    if (it == group_of.end()) continue;
    parts[it->second].images.push_back(image);
    camera_ids[it->second].insert(image.camera_id);
  }
  for (const Point3D& point : model.points3D) {
    const auto it = group_of.find(point.track.front().image_id);
    if (it != group_of.end()) parts[it->second].points3D.push_back(point);
  }
  for (size_t g = 0; g < parts.size(); ++g) {
    for (const Camera& camera : model.cameras) {
      if (camera_ids[g].count(camera.camera_id)) parts[g].cameras.push_back(camera);
    }
  }
  std::vector<Reconstruction> kept;
  for (Reconstruction& part : parts) {
    if (part.images.size() < std::max<size_t>(min_num_images, 1) || part.points3D.empty()) continue;
    part.RebuildIndex();
    kept.push_back(std::move(part));
  }
  std::stable_sort(kept.begin(), kept.end(), [](const Reconstruction& a, const Reconstruction& b) {
    return a.images.size() > b.images.size();
  });
  return kept;
}

}  // namespace deepaat
