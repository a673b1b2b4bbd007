#pragma once
// "No silent garbage": after the global BA every image is checked (enough
// 3D observations, low reprojection error, close to its GPS). An image that
// fails is removed from the model -- left unregistered rather than placed
// wrongly -- with a log line saying which and why; points left with fewer
// than two observations go with it. Clusters are summarised likewise.
#include <string>
#include <vector>

#include "colmap_ext/model.h"
#include "mapper/sfm/bundle_adjustment.h"

namespace deepaat {

struct ImageCheckOptions {
  int min_num_observations = 15;         // 2D points with a 3D point
  double max_mean_reproj_error_px = 2.0;  // over the image's observations
  double max_gps_distance_m = 30.0;       // |centre - GPS|; <= 0: off
};

struct ImageCheckResult {
  std::string name;
  std::string reason;  // why it failed
};

// Removes failing images from `model`; returns them in model order.
// `clusters` (scene image ids per cluster; may be empty) gets one summary
// line per cluster that lost images.
std::vector<ImageCheckResult> CheckImages(const ImageCheckOptions& options, const GpsPriors* gps,
                                          const std::vector<std::vector<uint32_t>>& cluster_image_ids,
                                          SparseModel* model);

// Removes the given images and their observations from the model (points
// left with < 2 observations are deleted).
void RemoveImages(const std::vector<uint32_t>& image_ids, SparseModel* model);

}  // namespace deepaat
