#include "mapper/pipeline/evaluation.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <nlohmann/json.hpp>
#include <sstream>
#include <unordered_map>

#include "colmap_ext/geometry/pose.h"
#include "colmap_ext/util/error.h"

namespace deepaat {
namespace {

nlohmann::json StatsJson(const ErrorStatistics& stats) {
  return {{"mean", stats.mean}, {"median", stats.median}, {"max", stats.max}};
}

}  // namespace

ErrorStatistics ComputeErrorStatistics(std::vector<double> values) {
  ErrorStatistics stats;
  if (values.empty()) return stats;
  std::sort(values.begin(), values.end());
  double sum = 0.0;
  for (double v : values) sum += v;
  stats.mean = sum / values.size();
  // The reported median is the conventional one (the mean of the two middle
  // values for an even count), as COLMAP and numpy report it; the robust
  // scales inside the mapper use util's rank-n/2 Median.
  const size_t n = values.size();
  stats.median = n % 2 == 1 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
  stats.max = values.back();
  return stats;
}

InlierClassification ClassifyInliers(const Reconstruction& model,
                                     const std::vector<ObservationLabel>& labels) {
  std::unordered_map<uint32_t, const Image*> images;
  for (const Image& image : model.images) images[image.image_id] = &image;
  InlierClassification result;
  for (const ObservationLabel& label : labels) {
    const auto it = images.find(label.image_id);
    bool predicted = false;
    if (it != images.end()) {
      if (label.point2D_idx >= it->second->points2D.size()) {
        ++result.num_unmatched_labels;
        continue;
      }
      predicted = it->second->points2D[label.point2D_idx].point3D_id != kInvalidPoint3DId;
    }
    ++result.num_labels;
    if (predicted && label.inlier) ++result.true_positives;
    if (predicted && !label.inlier) ++result.false_positives;
    if (!predicted && !label.inlier) ++result.true_negatives;
    if (!predicted && label.inlier) ++result.false_negatives;
  }
  const double tp = result.true_positives, fp = result.false_positives;
  const double tn = result.true_negatives, fn = result.false_negatives;
  if (result.num_labels > 0) result.accuracy = (tp + tn) / result.num_labels;
  if (tp + fp > 0) result.precision = tp / (tp + fp);
  if (tp + fn > 0) result.recall = tp / (tp + fn);
  if (result.precision + result.recall > 0) {
    result.f1 = 2 * result.precision * result.recall / (result.precision + result.recall);
  }
  return result;
}

EvaluationResult Evaluate(const Reconstruction& model, const Reconstruction& reference,
                          const EvaluationOptions& options,
                          const std::vector<ObservationLabel>* labels) {
  EvaluationResult result;
  result.registered = model.images.size();
  result.reference_registered = reference.images.size();
  result.points = model.points3D.size();
  {
    Reconstruction copy = model;
    copy.UpdatePointErrors();
    result.mean_reprojection_error_px = copy.MeanReprojectionError();
    result.observations = copy.NumObservations();
    result.mean_track_length = copy.MeanTrackLength();
  }

  std::vector<Eigen::Vector3d> model_centers, reference_centers;
  CommonImageCenters(model, reference, &model_centers, &reference_centers);
  result.common_images = model_centers.size();
  if (options.align) {
    RobustSim3Result robust;
    if (!AlignModels(model, reference, &options.alignment, &result.model_to_reference, &robust)) {
      result.alignment_failed = true;
      result.alignment_message = "cannot align: " + std::to_string(result.common_images) +
                                 " common images (need 3 not on one line)";
    } else {
      result.aligned = true;
      result.alignment_inliers = robust.num_inliers;
    }
  }

  if (!result.alignment_failed) {
    std::unordered_map<std::string, const Image*> model_by_name;
    for (const Image& image : model.images) model_by_name[image.name] = &image;
    const Sim3& sim = result.model_to_reference;
    std::vector<double> positions, rotations;
    for (const Image& ref : reference.images) {
      const auto it = model_by_name.find(ref.name);
      if (it == model_by_name.end()) continue;
      const Image& image = *it->second;
      ImageError error;
      error.name = ref.name;
      error.position_error = (sim.Apply(image.ProjectionCenter()) - ref.ProjectionCenter()).norm();
      error.rotation_error_deg =
          RotationAngleDeg(image.Rotation() * sim.R.transpose(), ref.Rotation());
      positions.push_back(error.position_error);
      rotations.push_back(error.rotation_error_deg);
      result.per_image.push_back(error);
    }
    result.position_error_m = ComputeErrorStatistics(positions);
    result.rotation_error_deg = ComputeErrorStatistics(rotations);
  }
  if (labels != nullptr) result.outliers = ClassifyInliers(model, *labels);
  return result;
}

std::string EvaluationToJson(const EvaluationResult& result) {
  nlohmann::json json;
  json["registered"] = result.registered;
  json["reference_registered"] = result.reference_registered;
  json["common_images"] = result.common_images;
  json["points"] = result.points;
  json["observations"] = result.observations;
  json["mean_track_length"] = result.mean_track_length;
  json["mean_reprojection_error_px"] = result.mean_reprojection_error_px;
  json["position_error_m"] = StatsJson(result.position_error_m);
  json["rotation_error_deg"] = StatsJson(result.rotation_error_deg);
  json["aligned"] = result.aligned;
  if (result.alignment_failed) json["alignment_error"] = result.alignment_message;
  if (result.aligned) {
    json["alignment"] = {{"scale", result.model_to_reference.scale},
                         {"inliers", result.alignment_inliers}};
  }
  nlohmann::json per_image = nlohmann::json::array();
  for (const ImageError& error : result.per_image) {
    per_image.push_back({{"name", error.name},
                         {"position_error_m", error.position_error},
                         {"rotation_error_deg", error.rotation_error_deg}});
  }
  json["per_image"] = per_image;
  if (result.outliers) {
    const InlierClassification& o = *result.outliers;
    json["outliers"] = {{"accuracy", o.accuracy},
                        {"precision", o.precision},
                        {"recall", o.recall},
                        {"f1", o.f1},
                        {"num_labels", o.num_labels},
                        {"num_unmatched_labels", o.num_unmatched_labels},
                        {"true_positives", o.true_positives},
                        {"false_positives", o.false_positives},
                        {"true_negatives", o.true_negatives},
                        {"false_negatives", o.false_negatives}};
  }
  return json.dump(2);
}

std::string EvaluationToTable(const EvaluationResult& result) {
  std::ostringstream out;
  out << std::fixed;
  auto row = [&out](const std::string& name) -> std::ostream& {
    out << "  " << std::left << std::setw(30) << name << std::right;
    return out;
  };
  out << "Evaluation\n";
  row("Registered images") << result.registered << "\n";
  row("Reference registered images") << result.reference_registered << "\n";
  row("Common images") << result.common_images << "\n";
  row("Points") << result.points << "\n";
  row("Observations") << result.observations << "\n";
  row("Mean track length") << std::setprecision(4) << result.mean_track_length << "\n";
  row("Mean reprojection error [px]")
      << std::setprecision(4) << result.mean_reprojection_error_px << "\n";
  if (result.alignment_failed) {
    row("Alignment") << result.alignment_message << "\n";
  } else {
    if (result.aligned) {
      row("Alignment (model -> reference)")
          << "sim3, scale " << std::setprecision(6) << result.model_to_reference.scale << ", "
          << result.alignment_inliers << " inlier images\n";
    } else {
      row("Alignment") << "none (same frame)\n";
    }
    out << "  " << std::left << std::setw(30) << "" << std::right << std::setw(12) << "mean"
        << std::setw(12) << "median" << std::setw(12) << "max"
        << "\n";
    auto stats = [&](const std::string& name, const ErrorStatistics& s, int precision) {
      row(name) << std::setprecision(precision) << std::setw(12) << s.mean << std::setw(12)
                << s.median << std::setw(12) << s.max << "\n";
    };
    stats("Position error [m]", result.position_error_m, 4);
    stats("Rotation error [deg]", result.rotation_error_deg, 5);
  }
  if (result.outliers) {
    const InlierClassification& o = *result.outliers;
    row("Labelled observations") << o.num_labels;
    if (o.num_unmatched_labels > 0) out << " (" << o.num_unmatched_labels << " not matched)";
    out << "\n";
    row("Inliers Acc / Pre / Rec / F1")
        << std::setprecision(4) << o.accuracy << " / " << o.precision << " / " << o.recall << " / "
        << o.f1 << "\n";
  }
  return out.str();
}

}  // namespace deepaat
