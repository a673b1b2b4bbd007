#include "mapper/pipeline/mapper_report.h"

#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "colmap_ext/util/error.h"

namespace deepaat {
namespace {

using Json = nlohmann::ordered_json;

Json TimingsJson(const MapperTimings& t) {
  return {{"read_s", t.read_s},
          {"camera_calibration_s", t.calibration_s},
          {"clustering_s", t.clustering_s},
          {"pose_init_s", t.network_s},
          {"triangulation_s", t.triangulation_s},
          {"bundle_adjustment_s", t.ba_s},
          {"image_checks_s", t.checks_s},
          {"point_colors_s", t.colors_s},
          {"write_s", t.write_s},
          {"total_s", t.total_s}};
}

Json ImageJson(const ImageOutcome& image) {
  Json json = {{"name", image.name},
               {"image_id", image.image_id},
               {"registered", image.registered},
               {"model", image.model},
               {"reason", image.reason},
               {"rejected_point2D_idxs", image.rejected_point2D_idxs}};
  return json;
}

Json ClusterJson(const ClusterOutcome& cluster) {
  return {{"images", cluster.images},
          {"num_initialised", cluster.num_initialised},
          {"num_scored_observations", cluster.num_scored_observations},
          {"num_rejected_observations", cluster.num_rejected_observations},
          {"replaced_rotations", cluster.replaced_rotations},
          {"time_s", cluster.time_s}};
}

Json ModelJson(const ModelFigures& model) {
  return {{"path", model.path},
          {"num_images", model.num_images},
          {"num_points", model.num_points},
          {"num_observations", model.num_observations},
          {"mean_track_length", model.mean_track_length},
          {"mean_reprojection_error_px", model.mean_reprojection_error_px}};
}

Json AdjustmentJson(const BundleAdjustmentSummary& ba) {
  return {{"success", ba.success},
          {"num_images", ba.num_images},
          {"num_points", ba.num_points},
          {"num_observations", ba.num_residuals},
          {"num_iterations", ba.num_iterations},
          {"initial_median_error_px", ba.initial_median_error_px},
          {"final_median_error_px", ba.final_median_error_px},
          {"time_s", ba.time_s}};
}

// The figures over all models, weighted as model_analyzer would over one.
ModelFigures Totals(const std::vector<ModelFigures>& models) {
  ModelFigures total;
  double error_sum = 0.0;
  for (const ModelFigures& model : models) {
    total.num_images += model.num_images;
    total.num_points += model.num_points;
    total.num_observations += model.num_observations;
    error_sum += model.mean_reprojection_error_px * model.num_points;
  }
  if (total.num_points > 0) {
    total.mean_track_length = double(total.num_observations) / total.num_points;
    total.mean_reprojection_error_px = error_sum / total.num_points;
  }
  return total;
}

}  // namespace

ModelFigures FiguresOf(const Reconstruction& model) {
  ModelFigures figures;
  figures.num_images = model.images.size();
  figures.num_points = model.points3D.size();
  figures.num_observations = model.NumObservations();
  figures.mean_track_length = model.MeanTrackLength();
  figures.mean_reprojection_error_px = model.MeanReprojectionError();
  return figures;
}

std::string FormatModelFigures(const ModelFigures& figures) {
  std::ostringstream out;
  out << figures.num_images << " images, " << figures.num_points << " points, "
      << figures.num_observations << " observations, mean track length "
      << figures.mean_track_length << ", mean reprojection error "
      << figures.mean_reprojection_error_px << " px";
  return out.str();
}

size_t MapperReport::NumRegisteredImages() const {
  size_t registered = 0;
  for (const ImageOutcome& image : images) registered += image.registered;
  return registered;
}

std::string FormatMapperReport(const MapperReport& report) {
  const MapperTimings& t = report.timings;
  std::ostringstream out;
  char line[160];
  out << "Timing:\n";
  const std::pair<const char*, double> rows[] = {{"read + tracks", t.read_s},
                                                 {"camera calibration", t.calibration_s},
                                                 {"clustering", t.clustering_s},
                                                 {"network / pose init", t.network_s},
                                                 {"triangulation", t.triangulation_s},
                                                 {"bundle adjustment", t.ba_s},
                                                 {"image checks", t.checks_s},
                                                 {"point colours", t.colors_s},
                                                 {"write", t.write_s},
                                                 {"total", t.total_s}};
  for (const auto& [name, seconds] : rows) {
    std::snprintf(line, sizeof(line), "  %-20s %9.3f s\n", name, seconds);
    out << line;
  }
  const ModelFigures total = Totals(report.models);
  out << "Summary:\n";
  std::snprintf(line, sizeof(line), "  Models: %zu\n  Registered images: %zu / %zu\n",
                report.models.size(), total.num_images, report.num_images);
  out << line;
  std::snprintf(line, sizeof(line),
                "  Points: %zu\n  Observations: %zu\n  Mean track length: %.6f\n"
                "  Mean reprojection error: %.6f px\n",
                total.num_points, total.num_observations, total.mean_track_length,
                total.mean_reprojection_error_px);
  out << line;
  out << "  GPS outliers: " << report.gps_outliers.size();
  for (size_t k = 0; k < report.gps_outliers.size(); ++k) {
    std::snprintf(line, sizeof(line), "%s%s %.1f m", k == 0 ? " (" : ", ",
                  report.gps_outliers[k].image_name.c_str(), report.gps_outliers[k].residual_m);
    out << line;
  }
  out << (report.gps_outliers.empty() ? "\n" : ")\n");
  return out.str();
}

std::string MapperReportJson(const MapperReport& report) {
  Json json;
  json["format"] = "deepaat_mapper_report";
  json["version"] = 1;
  const ModelFigures total = Totals(report.models);
  json["summary"] = {{"num_images", report.num_images},
                     {"num_registered_images", report.NumRegisteredImages()},
                     {"num_tracks", report.num_tracks},
                     {"num_components", report.num_components},
                     {"num_clusters", report.num_clusters},
                     {"num_models", report.models.size()},
                     {"num_points", total.num_points},
                     {"num_observations", total.num_observations},
                     {"mean_track_length", total.mean_track_length},
                     {"mean_reprojection_error_px", total.mean_reprojection_error_px},
                     {"restarted_classically", report.restarted_classically},
                     {"kept_classical", report.kept_classical},
                     {"kept_recalibrated", report.kept_recalibrated}};
  json["options"] = Json::object();
  for (const auto& [flag, value] : report.options) json["options"][flag] = Json::parse(value);
  json["timings"] = TimingsJson(report.timings);
  json["models"] = Json::array();
  for (const ModelFigures& model : report.models) json["models"].push_back(ModelJson(model));
  json["images"] = Json::array();
  for (const ImageOutcome& image : report.images) json["images"].push_back(ImageJson(image));
  json["clusters"] = Json::array();
  for (const ClusterOutcome& cluster : report.clusters) {
    json["clusters"].push_back(ClusterJson(cluster));
  }
  json["camera_calibrations"] = Json::array();
  for (const CameraCalibration& c : report.camera_calibrations) {
    json["camera_calibrations"].push_back({{"camera_id", c.camera_id},
                                           {"num_pairs", c.num_pairs},
                                           {"k_estimated", c.k_estimated},
                                           {"median_sampson_px_k0", c.median_error_px_before},
                                           {"median_sampson_px_estimated", c.median_error_px_after},
                                           {"applied", c.applied}});
  }
  json["gps_outliers"] = Json::array();
  for (const GpsOutlier& outlier : report.gps_outliers) {
    json["gps_outliers"].push_back(
        {{"image", outlier.image_name}, {"residual_m", outlier.residual_m}});
  }
  json["bundle_adjustments"] = Json::array();
  for (const BundleAdjustmentSummary& ba : report.adjustments) {
    json["bundle_adjustments"].push_back(AdjustmentJson(ba));
  }
  return json.dump(1) + "\n";
}

void WriteMapperReport(const MapperReport& report, const std::string& path) {
  // Written beside the target and renamed: a reader never sees half a file.
  const std::string temp = path + ".partial-" + std::to_string(getpid());
  {
    std::ofstream file(temp, std::ios::trunc);
    file << MapperReportJson(report);
    file.close();
    if (!file) {
      std::filesystem::remove(temp);
      throw Error("cannot write the report " + path);
    }
  }
  std::error_code error;
  std::filesystem::rename(temp, path, error);
  if (error) {
    std::filesystem::remove(temp);
    throw Error("cannot write the report " + path + ": " + error.message());
  }
}

}  // namespace deepaat
