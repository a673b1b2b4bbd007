#include "mapper/pipeline/point_colors.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <unordered_map>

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

}  // namespace

PointColorStats ExtractPointColors(const std::string& image_path, SparseModel* model) {
  PointColorStats stats;
  std::unordered_map<uint64_t, size_t> point_index;
  for (size_t i = 0; i < model->points3D.size(); ++i) point_index[model->points3D[i].point3D_id] = i;
  std::vector<Eigen::Vector3d> sum(model->points3D.size(), Eigen::Vector3d::Zero());
  std::vector<int> count(model->points3D.size(), 0);
  std::string first_missing;
  for (const ModelImage& image : model->images) {
    const std::string path = (std::filesystem::path(image_path) / image.name).string();
    const cv::Mat pixels =
        std::filesystem::exists(path) ? cv::imread(path, cv::IMREAD_COLOR) : cv::Mat();
    if (pixels.empty()) {
      if (stats.num_images_missing++ == 0) first_missing = path;
      continue;
    }
    ++stats.num_images_read;
    for (const ModelPoint2D& point2D : image.points2D) {
      if (point2D.point3D_id == kInvalidPoint3DId) continue;
      const auto it = point_index.find(point2D.point3D_id);
      Eigen::Vector3d bgr;
      if (it == point_index.end() || !SampleBgr(pixels, point2D.xy, &bgr)) continue;
      sum[it->second] += bgr;
      ++count[it->second];
    }
  }
  for (size_t i = 0; i < model->points3D.size(); ++i) {
    if (count[i] == 0) continue;
    const Eigen::Vector3d bgr = sum[i] / count[i];
    for (int c = 0; c < 3; ++c) {
      model->points3D[i].rgb[c] = uint8_t(std::lround(std::clamp(bgr[2 - c], 0.0, 255.0)));
    }
  }
  if (stats.num_images_missing > 0) {
    std::printf("  warning: %zu of %zu images not readable (first: %s); their colours skipped\n",
                stats.num_images_missing, model->images.size(), first_missing.c_str());
  }
  return stats;
}

}  // namespace deepaat
