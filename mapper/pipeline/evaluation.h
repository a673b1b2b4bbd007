#pragma once
// `deepaat evaluate`: a model against a reference (ground truth or another
// reconstruction), and the model's inlier decisions against labels.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "mapper/io/observation_labels.h"
#include "mapper/scene/reconstruction.h"
#include "mapper/sfm/similarity_alignment.h"

namespace deepaat {

struct ErrorStatistics {
  double mean = 0.0;
  double median = 0.0;
  double max = 0.0;
};
ErrorStatistics ComputeErrorStatistics(std::vector<double> values);

// Binary classification of observations, positive = inlier (the paper's
// Acc / Pre / Rec / F1).
struct InlierClassification {
  size_t num_labels = 0;            // labelled observations of images the model has
  size_t num_unmatched_labels = 0;  // labels naming images / keypoints not in the model
  size_t true_positives = 0, false_positives = 0;
  size_t true_negatives = 0, false_negatives = 0;
  double accuracy = 0.0, precision = 0.0, recall = 0.0, f1 = 0.0;
};

// A labelled observation is a predicted inlier when the model keeps it in
// a point3D track (its points2D entry has a valid point3D_id). Labels of
// images the model did not register count as predicted outliers.
InlierClassification ClassifyInliers(const Reconstruction& model,
                                     const std::vector<ObservationLabel>& labels);

struct ImageError {
  std::string name;
  double position_error = 0.0;      // |c_model' - c_ref|, reference units (m)
  double rotation_error_deg = 0.0;  // angle of R_model' R_ref^T
};

struct EvaluationOptions {
  // Align the model to the reference (robust sim3 on common camera centres)
  // before comparing; off when both are already in the same ENU frame.
  bool align = true;
  RobustSim3Options alignment;
};

struct EvaluationResult {
  size_t registered = 0;            // images in the model
  size_t reference_registered = 0;  // images in the reference
  size_t common_images = 0;         // by name
  size_t points = 0;                // points3D of the model
  size_t observations = 0;
  double mean_track_length = 0.0;
  double mean_reprojection_error_px = 0.0;  // of the model (its poses)
  ErrorStatistics position_error_m;
  ErrorStatistics rotation_error_deg;
  bool aligned = false;
  bool alignment_failed = false;  // align requested, too few common images
  std::string alignment_message;
  Sim3 model_to_reference;
  size_t alignment_inliers = 0;
  std::vector<ImageError> per_image;  // common images, reference order
  std::optional<InlierClassification> outliers;
};

// Errors are expressed in the reference's frame and units. The model's
// mean reprojection error is recomputed from its poses and cameras.
EvaluationResult Evaluate(const Reconstruction& model, const Reconstruction& reference,
                          const EvaluationOptions& options,
                          const std::vector<ObservationLabel>* labels = nullptr);

// The fixed-key JSON of `deepaat evaluate --json` (per_image included).
std::string EvaluationToJson(const EvaluationResult& result);
// The human table of `deepaat evaluate`.
std::string EvaluationToTable(const EvaluationResult& result);

}  // namespace deepaat
