#pragma once
// Loss, metrics and the training loop behind `deepaat train`.
#include <string>
#include <vector>

#include "network/torch_model.h"
#include "network/training_data.h"

namespace deepaat {

struct LossWeights {
  double outlier = 1.0;  // 0 trains without the outlier head (ablation)
  double rotation = 0.9;
  double position = 0.1;
};

struct LossTerms {
  torch::Tensor total;
  double bce = 0, rotation = 0, position = 0;
};

// outlier * BCE(logits, labels) + 0.9 mean |q - q*| + 0.1 mean |d - d*| (metres, target
// made mean-free), the quaternion compared with whichever sign of the target
// is closer; a 6-D head's term is |R - R*|_F / (2 sqrt 2) instead.
LossTerms ComputeLoss(const ModelOutput& output, const TrainingSample& sample,
                      const LossWeights& weights = LossWeights());

// Back-propagates `loss` and steps the optimiser, unless the loss or a
// gradient is not finite: then no weight changes and it returns false (one
// NaN step turns every weight into NaN, and the run cannot recover).
bool OptimizerStepIfFinite(const torch::Tensor& loss, DeepAATModel model,
                           torch::optim::Adam* optimizer);

// Outlier classification (positive class = inlier, score > threshold) and
// pose errors of one or more clusters, accumulated.
struct Metrics {
  double tp = 0, fp = 0, tn = 0, fn = 0;
  double rotation_error_sum = 0, position_error_sum = 0, gps_error_sum = 0;
  double num_cameras = 0;

  void Add(const ModelOutput& output, const TrainingSample& sample, float threshold = 0.5f);
  void Add(const Metrics& other);
  double Accuracy() const;
  double Precision() const;
  double Recall() const;
  double F1() const;
  double InlierFraction() const;  // of the labels
  double AllInlierF1() const;     // F1 of calling everything an inlier
  double RotationErrorDeg() const { return rotation_error_sum / std::max(1.0, num_cameras); }
  double PositionError() const { return position_error_sum / std::max(1.0, num_cameras); }
  double GpsError() const { return gps_error_sum / std::max(1.0, num_cameras); }
};

// Camera centres (ENU) from the model's offsets.
std::vector<Eigen::Vector3d> PredictedCenters(const ModelOutput& output, const ClusterInput& input);

struct TrainOptions {
  std::vector<std::string> train_dirs;
  std::vector<std::string> val_dirs;
  std::string output_path;
  std::string checkpoint_path;  // "" = output_path + ".ckpt"
  bool resume = false;
  // Weights file to start from (fine-tuning): its tensors whose name and
  // shape match the model; ignored when resuming (the checkpoint has them).
  std::string init_weights;
  ModelOptions model;
  int num_steps = 2000;
  double lr = 1e-3;
  double lr_decay = 0.9;  // multiplied every lr_decay_steps (exponential)
  int lr_decay_steps = 200;
  double measurement_noise = 0.01;
  SampleOptions sample;
  int val_every = 100;
  int num_val_samples = 8;
  int num_threads = 2;
  uint64_t seed = 1;
  LossWeights loss;
  TrainingBlockOptions block;
};

// Prints a progress line per step and a validation line every val_every
// steps; writes the best-on-validation weights to output_path (the latest
// if there is no validation set) and a checkpoint for --resume.
void Train(const TrainOptions& options);

}  // namespace deepaat
