#include "mapper/io/point_colors.h"

#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>

#include "colmap_ext/util/logging.h"

namespace deepaat {
namespace {

// Bilinear BGR at COLMAP pixel coordinates (pixel centres at +0.5).
bool SampleBgr(const cv::Mat& image, const Eigen::Vector2d& xy, Eigen::Vector3d* bgr) {
  const double x = xy.x() - 0.5, y = xy.y() - 0.5;
  const int x0 = int(std::floor(x)), y0 = int(std::floor(y));
  if (x0 < 0 || y0 < 0 || x0 + 1 >= image.cols || y0 + 1 >= image.rows) return false;
  const double fx = x - x0, fy = y - y0;
  auto at = [&](int yy, int xx) {
    const cv::Vec3b& p = image.at<cv::Vec3b>(yy, xx);
    return Eigen::Vector3d(p[0], p[1], p[2]);
  };
  *bgr = (1 - fy) * ((1 - fx) * at(y0, x0) + fx * at(y0, x0 + 1)) +
         fy * ((1 - fx) * at(y0 + 1, x0) + fx * at(y0 + 1, x0 + 1));
  return true;
}

uint8_t ToByte(double value) { return uint8_t(std::lround(std::clamp(value, 0.0, 255.0))); }

}  // namespace

PointColorReader::PointColorReader(const std::string& image_path, const Scene& scene)
    : image_path_(image_path), scene_(scene), colors_(scene.images.size()) {
  for (size_t i = 0; i < scene.images.size(); ++i) image_index_[scene.images[i].image_id] = i;
  thread_ = std::thread([this] { ReadImages(); });
}

PointColorReader::~PointColorReader() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
}

void PointColorReader::ReadImages() {
  // Idle cycles only: the pose computation keeps its cores (Linux nice is
  // per thread).
  setpriority(PRIO_PROCESS, static_cast<id_t>(syscall(SYS_gettid)), 19);
  for (size_t i = 0; i < scene_.images.size() && !stop_; ++i) {
    const SceneImage& image = scene_.images[i];
    const std::string path = (std::filesystem::path(image_path_) / image.name).string();
    const cv::Mat pixels =
        std::filesystem::exists(path) ? cv::imread(path, cv::IMREAD_COLOR) : cv::Mat();
    if (pixels.empty()) continue;
    std::vector<KeypointColor>& colors = colors_[i];
    colors.resize(image.keypoints.size());
    for (size_t k = 0; k < image.keypoints.size(); ++k) {
      Eigen::Vector3d bgr;
      if (!SampleBgr(pixels, image.keypoints[k], &bgr)) continue;
      colors[k] = {ToByte(bgr[0]), ToByte(bgr[1]), ToByte(bgr[2]), true};
    }
  }
}

PointColorStats PointColorReader::Apply(Reconstruction* model) {
  if (thread_.joinable()) thread_.join();
  PointColorStats stats;
  std::unordered_map<uint64_t, size_t> point_index;
  for (size_t i = 0; i < model->points3D.size(); ++i)
    point_index[model->points3D[i].point3D_id] = i;
  std::vector<Eigen::Vector3d> sum(model->points3D.size(), Eigen::Vector3d::Zero());
  std::vector<int> count(model->points3D.size(), 0);
  for (const Image& image : model->images) {
    const auto scene_image = image_index_.find(image.image_id);
    const std::vector<KeypointColor>* colors =
        scene_image == image_index_.end() ? nullptr : &colors_[scene_image->second];
    if (colors == nullptr || colors->empty()) {
      if (stats.num_images_missing++ == 0) {
        stats.first_missing = (std::filesystem::path(image_path_) / image.name).string();
      }
      continue;
    }
    ++stats.num_images_read;
    for (size_t k = 0; k < image.points2D.size() && k < colors->size(); ++k) {
      const KeypointColor& color = (*colors)[k];
      if (image.points2D[k].point3D_id == kInvalidPoint3DId || !color.inside) continue;
      const auto it = point_index.find(image.points2D[k].point3D_id);
      if (it == point_index.end()) continue;
      sum[it->second] += Eigen::Vector3d(color.b, color.g, color.r);
      ++count[it->second];
    }
  }
  for (size_t i = 0; i < model->points3D.size(); ++i) {
    if (count[i] == 0) continue;
    const Eigen::Vector3d bgr = sum[i] / count[i];
    for (int c = 0; c < 3; ++c) model->points3D[i].rgb[c] = ToByte(bgr[2 - c]);
  }
  if (stats.num_images_missing > 0) {
    LOG(WARNING) << stats.num_images_missing << " of " << model->images.size()
                 << " images not readable (first: " << stats.first_missing
                 << "); their colours skipped";
  }
  return stats;
}

}  // namespace deepaat
