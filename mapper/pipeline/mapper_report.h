#pragma once
// What a mapper run did, for its log, for scripts (`--report_path`, JSON:
// docs/formats.md) and for callers of Mapper::Solve: per stage the time,
// per image whether it was registered and if not why, per cluster the
// rotations the guard replaced and the observations the network rejected.
#include <cstddef>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "mapper/scene/reconstruction.h"
#include "mapper/sfm/bundle_adjustment.h"
#include "mapper/sfm/camera_calibration.h"

namespace deepaat {

// Seconds per stage. Mapper::Solve fills the stages it runs; the caller
// that reads and writes (the CLI) adds read, colours, write and total.
struct MapperTimings {
  double read_s = 0, calibration_s = 0, clustering_s = 0, network_s = 0, triangulation_s = 0,
         ba_s = 0, checks_s = 0, colors_s = 0, write_s = 0, total_s = 0;
};

// One image of the scene.
struct ImageOutcome {
  std::string name;
  uint32_t image_id = 0;
  bool registered = false;
  int model = -1;      // index of the model (OUT/k) holding it; -1 if unregistered
  std::string reason;  // why it is unregistered (the log's words); empty if registered
  // Observations of the image the network judged outliers in the pose
  // initialisation (point2D indices, ascending).
  std::vector<uint32_t> rejected_point2D_idxs;
};

struct ClusterOutcome {
  std::vector<std::string> images;  // the cluster's images
  size_t num_initialised = 0;
  size_t num_scored_observations = 0;
  size_t num_rejected_observations = 0;
  // Images whose predicted rotation the rotation guard replaced by the
  // averaged pair rotation.
  std::vector<std::string> replaced_rotations;
  double time_s = 0.0;
};

// An image whose GPS prior disagrees with where the images place it
// (filled by the GPS outlier check; empty when none runs).
struct GpsOutlier {
  std::string image_name;
  double residual_m = 0.0;  // |centre - GPS|
};

// Figures of one output model (as `colmap model_analyzer` gives them).
struct ModelFigures {
  std::string path;  // where the caller wrote it; empty if not written
  size_t num_images = 0, num_points = 0, num_observations = 0;
  double mean_track_length = 0.0;
  double mean_reprojection_error_px = 0.0;
};
ModelFigures FiguresOf(const Reconstruction& model);
// "N images, P points, O observations, mean track length L, mean
// reprojection error E px" (the log's "Wrote" line).
std::string FormatModelFigures(const ModelFigures& figures);

struct MapperReport {
  size_t num_images = 0;  // in the scene
  size_t num_tracks = 0;
  size_t num_components = 0;
  size_t num_clusters = 0;
  std::vector<ImageOutcome> images;      // every scene image, in scene order
  std::vector<ClusterOutcome> clusters;  // in clustering order
  std::vector<GpsOutlier> gps_outliers;
  std::vector<CameraCalibration> camera_calibrations;  // cameras the calibration stage judged
  std::vector<ModelFigures> models;                    // OUT/0, OUT/1, ...
  std::vector<BundleAdjustmentSummary> adjustments;    // coarse + global, in order
  MapperTimings timings;
  // The network start left initialised images unregistered, so the run was
  // made again from the classical start (unless
  // MapperOptions::skip_classical_restart);
  // kept_classical: this report is that second run's.
  bool restarted_classically = false;
  bool kept_classical = false;
  // A run that lost most images was made again through cameras calibrated
  // from their pairs (camera_calibrations non-empty); kept_recalibrated:
  // this report is that run's.
  bool kept_recalibrated = false;
  // The effective options: every flag of the command and its value as JSON
  // text, in declaration order (set by the command line layer).
  std::vector<std::pair<std::string, std::string>> options;

  size_t NumRegisteredImages() const;
};

// The final timing breakdown and summary (model_analyzer figures).
std::string FormatMapperReport(const MapperReport& report);

// The report as JSON (keys: docs/formats.md), written to a temporary file
// renamed into place; deepaat::Error if it cannot be written.
std::string MapperReportJson(const MapperReport& report);
void WriteMapperReport(const MapperReport& report, const std::string& path);

}  // namespace deepaat
