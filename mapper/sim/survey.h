#pragma once
// A simulated UAV survey held in memory: the world, the true camera and
// poses, GPS, keypoints (with what each one truly is), matches and labels.
// SimulateSurvey() builds it; survey_writer.h writes it as a COLMAP
// database + ground truth. Descriptors are not stored (5,000 images would
// need gigabytes) but regenerated per image by descriptors.h.
#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "colmap_ext/camera_models.h"
#include "colmap_ext/database.h"
#include "mapper/scene/enu_frame.h"
#include "mapper/sim/flight_plan.h"
#include "mapper/sim/gps_model.h"
#include "mapper/sim/simulation_options.h"
#include "mapper/sim/terrain.h"

namespace deepaat::sim {

constexpr uint32_t kNoPoint = std::numeric_limits<uint32_t>::max();

enum class KeypointKind : uint8_t {
  kPoint = 0,       // projection of a 3D point (+ noise)
  kClutter = 1,     // texture seen in one image only
  kWrongMatch = 2,  // look-alike that a wrong match landed on
};

struct SimKeypoint {
  // Descriptor prototype: the 3D point's, the clutter texture's, or (for a
  // wrong match) the one of the keypoint it was matched with.
  uint64_t prototype_key = 0;
  float x = 0.0f, y = 0.0f;         // pixels, COLMAP convention, with noise
  float scale = 1.0f;               // pixels
  float orientation = 0.0f;         // radians
  uint32_t point_index = kNoPoint;  // into SimulatedSurvey::points if kPoint
  KeypointKind kind = KeypointKind::kClutter;
};

// Label of a keypoint: not in any verified match, or whether it truly is
// the projection of the 3D point its match component (track) stands for.
enum class KeypointLabel : int8_t { kUnmatched = -1, kOutlier = 0, kInlier = 1 };

struct SimulatedImage {
  uint32_t image_id = 0;
  std::string name;
  PlannedImage plan;
  CameraPose pose;                                    // truth, world (ENU) -> camera
  Eigen::Vector3d gps_enu = Eigen::Vector3d::Zero();  // measured, outlier offset included
  GpsOutlierOffset gps_outlier;
  std::vector<SimKeypoint> keypoints;
  std::vector<KeypointLabel> labels;  // per keypoint
};

struct SimulatedPair {
  uint32_t image_index1 = 0;  // < image_index2, so image_id1 < image_id2
  uint32_t image_index2 = 0;
  // two_view_geometries rows (empty when fewer than min_num_inliers).
  FeatureMatches verified;
  // Putative matches that failed verification; `matches` = verified + these.
  FeatureMatches rejected;
  uint32_t num_true = 0;   // correct matches among the putative ones
  uint32_t num_wrong = 0;  // wrong matches placed near the epipolar line
};

struct SurveyStats {
  size_t num_points = 0;
  size_t num_keypoints = 0;
  size_t num_pairs = 0;
  size_t num_verified_pairs = 0;
  size_t num_verified_true = 0;   // correct matches in verified pairs
  size_t num_verified_wrong = 0;  // wrong matches in verified pairs
  size_t num_rejected = 0;        // putative matches outside two_view_geometries
  size_t num_labelled = 0;
  size_t num_labelled_outliers = 0;
  double seconds = 0.0;
};

struct SimulatedSurvey {
  SimulationOptions options;
  EnuFrame enu_frame;
  Camera camera;        // truth
  Camera prior_camera;  // what the database says (EXIF focal, k = 0)
  FlightGeometry geometry;
  Terrain terrain;
  std::vector<SurfacePoint> points;
  std::vector<SimulatedImage> images;  // capture order; image_id = index + 1
  std::vector<SimulatedPair> pairs;    // sorted by (image_index1, image_index2)
  SurveyStats stats;

  // True projection (distorted pixels) of X into image `image_index`;
  // false if X is behind the camera.
  bool Project(size_t image_index, const Eigen::Vector3d& X, Eigen::Vector2d* pixel) const;
};

SimulatedSurvey SimulateSurvey(const SimulationOptions& options);

// Database rows of image `image_index`: keypoints as 6 columns
// (x, y, a11, a12, a21, a22) like SIFT, and 128-d uint8 descriptors.
FeatureKeypoints SurveyKeypoints(const SimulatedSurvey& survey, size_t image_index);

// Two-view geometry of a verified pair as a matcher would store it: E, H
// (pixels) and F estimated from the noisy verified matches with the
// database's prior camera; config PLANAR_OR_PANORAMIC when H explains most
// of E's inliers, else CALIBRATED.
TwoViewGeometry SurveyTwoViewGeometry(const SimulatedSurvey& survey, const SimulatedPair& pair);

// `matches` table rows: verified and rejected, sorted by keypoint in image 1.
FeatureMatches PutativeMatches(const SimulatedPair& pair);

}  // namespace deepaat::sim
