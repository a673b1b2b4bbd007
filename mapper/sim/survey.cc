#include "mapper/sim/survey.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include "colmap_ext/util/logging.h"
#include "colmap_ext/util/timer.h"
#include "mapper/sim/gps_model.h"
#include "mapper/sim/ground_truth.h"
#include "mapper/sim/matching.h"
#include "mapper/sim/observations.h"
#include "mapper/sim/random.h"

namespace deepaat::sim {
namespace {

class Progress {
 public:
  explicit Progress(bool verbose) : verbose_(verbose) {}
  double Seconds() const { return timer_.ElapsedSeconds(); }
  void Print(const std::string& message) const {
    if (!verbose_) return;
    char time[32];
    std::snprintf(time, sizeof(time), "[%7.2f s] ", Seconds());
    LOG(INFO) << "simulate: " << time << message;
  }

 private:
  bool verbose_;
  Timer timer_;
};

void MakeCameras(const CameraOptions& options, std::mt19937_64& rng, Camera* camera,
                 Camera* prior) {
  camera->camera_id = 1;
  camera->model = CameraModelId::kSimpleRadial;
  camera->width = options.width;
  camera->height = options.height;
  camera->params = {
      options.focal_length_px, 0.5 * options.width + Normal(rng, options.principal_point_std_px),
      0.5 * options.height + Normal(rng, options.principal_point_std_px), options.radial_k};
  camera->has_prior_focal_length = true;
  *prior = *camera;
  prior->params = {options.focal_length_px *
                       (1.0 + Uniform(rng, -options.prior_focal_error, options.prior_focal_error)),
                   0.5 * options.width, 0.5 * options.height, 0.0};
}

// Keypoints in detection order would leak what they are (points first,
// clutter next, look-alikes last): shuffle each image and remap matches.
void ShuffleKeypoints(SimulatedSurvey* survey) {
  std::vector<std::vector<uint32_t>> new_index(survey->images.size());
  for (size_t i = 0; i < survey->images.size(); ++i) {
    std::vector<SimKeypoint>& keypoints = survey->images[i].keypoints;
    std::vector<uint32_t>& perm = new_index[i];
    perm.resize(keypoints.size());
    std::iota(perm.begin(), perm.end(), 0u);
    std::mt19937_64 rng = MakeRng(survey->options.seed, RngStream::kShuffle, i);
    std::shuffle(perm.begin(), perm.end(), rng);
    std::vector<SimKeypoint> shuffled(keypoints.size());
    for (size_t k = 0; k < keypoints.size(); ++k) shuffled[perm[k]] = keypoints[k];
    keypoints = std::move(shuffled);
  }
  const auto remap = [&](FeatureMatches* matches, uint32_t i, uint32_t j) {
    std::vector<std::pair<uint32_t, uint32_t>> rows(matches->rows());
    for (Eigen::Index r = 0; r < matches->rows(); ++r) {
      rows[r] = {new_index[i][(*matches)(r, 0)], new_index[j][(*matches)(r, 1)]};
    }
    std::sort(rows.begin(), rows.end());
    for (Eigen::Index r = 0; r < matches->rows(); ++r) {
      (*matches)(r, 0) = rows[r].first;
      (*matches)(r, 1) = rows[r].second;
    }
  };
  for (SimulatedPair& pair : survey->pairs) {
    remap(&pair.verified, pair.image_index1, pair.image_index2);
    remap(&pair.rejected, pair.image_index1, pair.image_index2);
  }
}

void GenerateTerrain(const std::vector<PlannedImage>& plan, const Progress& progress,
                     SimulatedSurvey* survey) {
  const SimulationOptions& options = survey->options;
  std::mt19937_64 terrain_rng = MakeRng(options.seed, RngStream::kTerrain);
  survey->terrain = Terrain::Generate(options.terrain, SurveyExtent(plan, options), terrain_rng);
  const Eigen::Vector2d size = survey->terrain.extent().sizes();
  char line[200];
  std::snprintf(line, sizeof(line), "terrain %.0f x %.0f m, heights %.1f .. %.1f m, %zu buildings",
                size.x(), size.y(), survey->terrain.MinHeight(), survey->terrain.MaxHeight(),
                survey->terrain.buildings().size());
  progress.Print(line);
}

// Flies the plan over the terrain: true poses, then the GPS the drone logs
// (correlated error plus outliers) along them.
void FlyImages(const std::vector<PlannedImage>& plan, const Progress& progress,
               SimulatedSurvey* survey) {
  const SimulationOptions& options = survey->options;
  std::mt19937_64 flight_rng = MakeRng(options.seed, RngStream::kFlight);
  const std::vector<CameraPose> poses =
      FlyPlan(plan, options.flight,
              survey->terrain.MeanGroundHeight() + options.flight.altitude_agl_m, flight_rng);
  std::vector<Eigen::Vector3d> centers;
  std::vector<double> times;
  std::vector<int> flights;
  for (size_t i = 0; i < plan.size(); ++i) {
    centers.push_back(poses[i].Center());
    times.push_back(plan[i].time_s);
    flights.push_back(plan[i].flight);
  }
  std::mt19937_64 gps_rng = MakeRng(options.seed, RngStream::kGps);
  const std::vector<Eigen::Vector3d> gps =
      SimulateGps(centers, times, flights, options.gps, gps_rng);
  std::mt19937_64 outlier_rng = MakeRng(options.seed, RngStream::kGpsOutliers);
  const std::vector<GpsOutlierOffset> outliers =
      SimulateGpsOutliers(plan.size(), options.gps, outlier_rng);
  survey->images.resize(plan.size());
  for (size_t i = 0; i < plan.size(); ++i) {
    SimulatedImage& image = survey->images[i];
    image.image_id = static_cast<uint32_t>(i + 1);
    char name[32];
    std::snprintf(name, sizeof(name), "IMG_%05zu.JPG", i + 1);
    image.name = name;
    image.plan = plan[i];
    image.pose = poses[i];
    image.gps_outlier = outliers[i];
    image.gps_enu = gps[i] + outliers[i].offset;
  }
  progress.Print(std::to_string(plan.size()) + " images in " +
                 std::to_string(plan.back().strip + 1) + " strips, " +
                 std::to_string(plan.back().flight + 1) + " flight(s)");
}

void SampleSurfacePoints(const Progress& progress, SimulatedSurvey* survey) {
  const SimulationOptions& options = survey->options;
  const double density = options.terrain.point_density_per_m2 > 0
                             ? options.terrain.point_density_per_m2
                             : AutoPointDensity(options);
  std::mt19937_64 points_rng = MakeRng(options.seed, RngStream::kPoints);
  survey->points = survey->terrain.SamplePoints(density, points_rng);
  progress.Print(std::to_string(survey->points.size()) + " surface points (" +
                 std::to_string(density).substr(0, 5) + " per m2)");
}

// Adds the counts of points, keypoints and matches to the labelling's.
void CountSurvey(SimulatedSurvey* survey) {
  const SimulatedSurvey& s = *survey;
  SurveyStats& stats = survey->stats;
  stats.num_points = s.points.size();
  for (const SimulatedImage& image : s.images) stats.num_keypoints += image.keypoints.size();
  stats.num_pairs = s.pairs.size();
  for (const SimulatedPair& pair : s.pairs) {
    stats.num_rejected += pair.rejected.rows();
    if (pair.verified.rows() == 0) continue;
    ++stats.num_verified_pairs;
    stats.num_verified_true += pair.num_true;
    stats.num_verified_wrong += pair.num_wrong;
  }
}

void PrintStats(const SurveyStats& stats, const Progress& progress) {
  char line[300];
  std::snprintf(line, sizeof(line),
                "%zu keypoints, %zu/%zu pairs verified, %zu true + %zu wrong verified matches "
                "(%.1f %% wrong), %zu labelled observations (%.1f %% outliers)",
                stats.num_keypoints, stats.num_verified_pairs, stats.num_pairs,
                stats.num_verified_true, stats.num_verified_wrong,
                100.0 * stats.num_verified_wrong /
                    std::max<size_t>(1, stats.num_verified_true + stats.num_verified_wrong),
                stats.num_labelled,
                100.0 * stats.num_labelled_outliers / std::max<size_t>(1, stats.num_labelled));
  progress.Print(line);
}

}  // namespace

bool SimulatedSurvey::Project(size_t image_index, const Eigen::Vector3d& X,
                              Eigen::Vector2d* pixel) const {
  const CameraPose& pose = images[image_index].pose;
  const Eigen::Vector3d Xc = pose.R * X + pose.t;
  if (Xc.z() <= 1e-6) return false;
  CamToImageT(camera.model, camera.params.data(), Xc.x() / Xc.z(), Xc.y() / Xc.z(), &pixel->x(),
              &pixel->y());
  return true;
}

SimulatedSurvey SimulateSurvey(const SimulationOptions& options) {
  options.Validate();
  const Progress progress(options.verbose);
  SimulatedSurvey survey;
  survey.options = options;
  survey.enu_frame = EnuFrame(options.gps.origin_latitude_deg, options.gps.origin_longitude_deg,
                              options.gps.origin_altitude_m);
  survey.geometry = ComputeFlightGeometry(options);

  const std::vector<PlannedImage> plan = PlanFlight(options);
  GenerateTerrain(plan, progress, &survey);
  std::mt19937_64 camera_rng = MakeRng(options.seed, RngStream::kCamera);
  MakeCameras(options.camera, camera_rng, &survey.camera, &survey.prior_camera);
  FlyImages(plan, progress, &survey);
  SampleSurfacePoints(progress, &survey);

  DetectKeypoints(&survey);
  progress.Print("keypoints detected");
  MatchImages(&survey);
  progress.Print(std::to_string(survey.pairs.size()) + " image pairs matched");
  ShuffleKeypoints(&survey);
  LabelKeypoints(&survey);

  CountSurvey(&survey);
  survey.stats.seconds = progress.Seconds();
  PrintStats(survey.stats, progress);
  return survey;
}

FeatureKeypoints SurveyKeypoints(const SimulatedSurvey& survey, size_t image_index) {
  const std::vector<SimKeypoint>& keypoints = survey.images[image_index].keypoints;
  FeatureKeypoints rows(keypoints.size(), 6);
  for (size_t k = 0; k < keypoints.size(); ++k) {
    const SimKeypoint& keypoint = keypoints[k];
    const float c = keypoint.scale * std::cos(keypoint.orientation);
    const float s = keypoint.scale * std::sin(keypoint.orientation);
    rows.row(k) << keypoint.x, keypoint.y, c, -s, s, c;
  }
  return rows;
}

TwoViewGeometry SurveyTwoViewGeometry(const SimulatedSurvey& survey, const SimulatedPair& pair) {
  TwoViewGeometry geometry;
  geometry.image_id1 = survey.images[pair.image_index1].image_id;
  geometry.image_id2 = survey.images[pair.image_index2].image_id;
  if (pair.verified.rows() == 0) return geometry;  // config UNDEFINED, as COLMAP leaves failures
  geometry.inlier_matches = pair.verified;
  // Estimated from the noisy verified matches with the prior camera as
  // COLMAP's matcher does (RANSAC, 4 px, planar if the homography explains
  // more than 80 % of the essential matrix's inliers), never copied from
  // the true relative pose.
  const Camera& camera = survey.prior_camera;
  std::vector<cv::Point2d> x1, x2;
  for (Eigen::Index r = 0; r < pair.verified.rows(); ++r) {
    const SimKeypoint& k1 = survey.images[pair.image_index1].keypoints[pair.verified(r, 0)];
    const SimKeypoint& k2 = survey.images[pair.image_index2].keypoints[pair.verified(r, 1)];
    const Eigen::Vector2d n1 = camera.ImageToCam(Eigen::Vector2d(k1.x, k1.y));
    const Eigen::Vector2d n2 = camera.ImageToCam(Eigen::Vector2d(k2.x, k2.y));
    x1.emplace_back(n1.x(), n1.y());
    x2.emplace_back(n2.x(), n2.y());
  }
  const double threshold = 4.0 / camera.MeanFocalLength();
  cv::Mat e_mask, h_mask;
  const cv::Mat E =
      cv::findEssentialMat(x1, x2, 1.0, cv::Point2d(0, 0), cv::RANSAC, 0.999, threshold, e_mask);
  const cv::Mat H = cv::findHomography(x1, x2, cv::RANSAC, threshold, h_mask, 2000, 0.999);
  // Where RANSAC finds no model, E and H stay zero (readers then estimate
  // their own).
  geometry.config = TwoViewConfig::kCalibrated;
  if (E.rows >= 3 && E.cols == 3 && !H.empty()) {
    cv::cv2eigen(E.rowRange(0, 3), geometry.E);  // several solutions: the first
    cv::cv2eigen(H, geometry.H);                 // normalised; carried to pixels below
    if (cv::countNonZero(h_mask) > 0.8 * cv::countNonZero(e_mask)) {
      geometry.config = TwoViewConfig::kPlanarOrPanoramic;
    }
  }
  const Eigen::Matrix3d K = camera.CalibrationMatrix();
  const Eigen::Matrix3d K_inv = K.inverse();
  geometry.H = K * geometry.H * K_inv;
  if (geometry.H(2, 2) != 0) geometry.H /= geometry.H(2, 2);
  geometry.F = K_inv.transpose() * geometry.E * K_inv;
  if (geometry.F.norm() > 0) geometry.F /= geometry.F.norm();
  return geometry;
}

FeatureMatches PutativeMatches(const SimulatedPair& pair) {
  std::vector<std::pair<uint32_t, uint32_t>> rows;
  rows.reserve(pair.verified.rows() + pair.rejected.rows());
  for (const FeatureMatches* matches : {&pair.verified, &pair.rejected}) {
    for (Eigen::Index r = 0; r < matches->rows(); ++r)
      rows.emplace_back((*matches)(r, 0), (*matches)(r, 1));
  }
  std::sort(rows.begin(), rows.end());
  FeatureMatches matches(rows.size(), 2);
  for (size_t r = 0; r < rows.size(); ++r) {
    matches(r, 0) = rows[r].first;
    matches(r, 1) = rows[r].second;
  }
  return matches;
}

}  // namespace deepaat::sim
