#include "network/training.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "colmap_ext/util/error.h"
#include "colmap_ext/util/logging.h"
#include "colmap_ext/util/timer.h"
#include "network/rotation_tensors.h"
#include "network/tensors.h"
#include "network/torch_threads.h"
#include "network/torch_weights.h"

namespace deepaat {

bool OptimizerStepIfFinite(const torch::Tensor& loss, DeepAATModel model,
                           torch::optim::Adam* optimizer) {
  optimizer->zero_grad();
  if (!std::isfinite(loss.item<double>())) return false;
  loss.backward();
  for (const torch::Tensor& parameter : model->parameters()) {
    const torch::Tensor& gradient = parameter.grad();
    if (gradient.defined() && !torch::isfinite(gradient).all().item<bool>()) {
      optimizer->zero_grad();
      return false;
    }
  }
  optimizer->step();
  return true;
}

namespace {

// Mean over cameras. Quaternion: |q - q*| with the closer sign of q*
// (= 2 sin(theta/4)). 6-D: |R - R*|_F / (2 sqrt 2) (= sin(theta/2)), the
// same slope at small angles, so the rotation weight means the same.
torch::Tensor RotationLoss(const ModelOutput& output, const torch::Tensor& target_quats) {
  if (output.six_d.defined()) {
    const torch::Tensor difference =
        SixDToMatrices(output.six_d) - QuaternionsToMatrices(target_quats);
    return difference.flatten(1).norm(2, 1).mean() / (2.0 * std::sqrt(2.0));
  }
  const torch::Tensor minus = (output.quats - target_quats).norm(2, 1);
  const torch::Tensor plus = (output.quats + target_quats).norm(2, 1);
  return torch::minimum(minus, plus).mean();
}

// Per camera, the angle (degrees) between predicted and target rotation.
torch::Tensor RotationErrorsDeg(const ModelOutput& output, const torch::Tensor& target_quats) {
  if (output.six_d.defined()) {
    return RotationAnglesDeg(SixDToMatrices(output.six_d.detach()),
                             QuaternionsToMatrices(target_quats));
  }
  const torch::Tensor dots = (output.quats.detach() * target_quats).sum(1).abs().clamp_max(1.0);
  return 2.0 * torch::acos(dots) * 180.0 / M_PI;
}

}  // namespace

LossTerms ComputeLoss(const ModelOutput& output, const TrainingSample& sample,
                      const LossWeights& weights) {
  LossTerms terms;
  const torch::Tensor bce = torch::binary_cross_entropy_with_logits(output.logits, sample.labels);
  const torch::Tensor rotation = RotationLoss(output, sample.target_quats);
  // The block-wide part of the GPS error is unobservable (the offsets are
  // mean-free), so the target is mean-free too; the error is taken in metres
  // because normalised offsets of a few metres in a 300 m cluster are too
  // small to move the shared layers next to the BCE term.
  const torch::Tensor target =
      sample.target_offsets - sample.target_offsets.mean(0, /*keepdim=*/true);
  const torch::Tensor position =
      (output.offsets - target).norm(2, 1).mean() * sample.input.gps_normalization.scale;
  terms.total = weights.outlier * bce + weights.rotation * rotation + weights.position * position;
  terms.bce = bce.item<double>();
  terms.rotation = rotation.item<double>();
  terms.position = position.item<double>();
  return terms;
}

std::vector<Eigen::Vector3d> PredictedCenters(const ModelOutput& output,
                                              const ClusterInput& input) {
  const torch::Tensor offsets = output.offsets.detach().to(torch::kFloat64).contiguous();
  const double* d = offsets.data_ptr<double>();
  std::vector<Eigen::Vector3d> centers;
  for (size_t m = 0; m < input.NumCameras(); ++m) {
    const GpsNormalization& g = input.gps_normalization;
    centers.push_back(g.Denormalize(g.Normalize(input.gps_enu[m]) +
                                    Eigen::Vector3d(d[3 * m], d[3 * m + 1], d[3 * m + 2])));
  }
  return centers;
}

void Metrics::Add(const ModelOutput& output, const TrainingSample& sample, float threshold) {
  const torch::Tensor predicted = (torch::sigmoid(output.logits.detach()) > threshold);
  const torch::Tensor truth = sample.labels > 0.5f;
  tp += (predicted & truth).sum().item<double>();
  fp += (predicted & ~truth).sum().item<double>();
  fn += (~predicted & truth).sum().item<double>();
  tn += (~predicted & ~truth).sum().item<double>();
  rotation_error_sum += RotationErrorsDeg(output, sample.target_quats).sum().item<double>();
  const std::vector<Eigen::Vector3d> centers = PredictedCenters(output, sample.input);
  for (size_t m = 0; m < centers.size(); ++m) {
    position_error_sum += (centers[m] - sample.target_centers[m]).norm();
    gps_error_sum += (sample.input.gps_enu[m] - sample.target_centers[m]).norm();
  }
  num_cameras += static_cast<double>(centers.size());
}

void Metrics::Add(const Metrics& o) {
  tp += o.tp;
  fp += o.fp;
  tn += o.tn;
  fn += o.fn;
  rotation_error_sum += o.rotation_error_sum;
  position_error_sum += o.position_error_sum;
  gps_error_sum += o.gps_error_sum;
  num_cameras += o.num_cameras;
}

double Metrics::Accuracy() const { return (tp + tn) / std::max(1.0, tp + tn + fp + fn); }
double Metrics::Precision() const { return tp / std::max(1.0, tp + fp); }
double Metrics::Recall() const { return tp / std::max(1.0, tp + fn); }
double Metrics::F1() const { return 2 * tp / std::max(1.0, 2 * tp + fp + fn); }
double Metrics::InlierFraction() const { return (tp + fn) / std::max(1.0, tp + tn + fp + fn); }
double Metrics::AllInlierF1() const {
  const double p = InlierFraction();
  return p > 0 ? 2 * p / (1 + p) : 0.0;
}

namespace {

std::vector<std::unique_ptr<TrainingBlock>> LoadBlocks(const std::vector<std::string>& dirs,
                                                       const TrainingBlockOptions& options,
                                                       const char* what) {
  std::vector<std::unique_ptr<TrainingBlock>> blocks;
  for (const std::string& dir : dirs) {
    const Timer timer;
    blocks.push_back(std::make_unique<TrainingBlock>(dir, options));
    const TrainingBlock& block = *blocks.back();
    char line[200];
    std::snprintf(line, sizeof(line),
                  ": %zu images (%zu with reference), %zu tracks, %.1f%% inlier observations, "
                  "%s reference, loaded in %.1f s",
                  block.scene().images.size(), block.candidate_images().size(),
                  block.scene().tracks.size(), 100.0 * block.InlierFraction(),
                  block.simulated() ? "ENU" : "GPS-aligned", timer.ElapsedSeconds());
    LOG(INFO) << what << " block " << dir << line;
  }
  return blocks;
}

ModelInput SampleInput(const TrainingSample& sample, double noise) {
  ModelInput input = ToModelInput(sample.input, kDefaultDescriptorScale);
  if (noise > 0) input.measurements.add_(torch::randn_like(input.measurements).mul_(noise));
  return input;
}

struct Validation {
  double loss = 0;
  Metrics metrics;
};

Validation Validate(DeepAATModel model, const std::vector<TrainingSample>& samples,
                    const LossWeights& weights) {
  Validation validation;
  c10::InferenceMode guard;
  for (const TrainingSample& sample : samples) {
    const ModelOutput output = model->forward(SampleInput(sample, 0.0));
    validation.loss += ComputeLoss(output, sample, weights).total.item<double>();
    validation.metrics.Add(output, sample);
  }
  validation.loss /= std::max<size_t>(1, samples.size());
  return validation;
}

void SaveCheckpoint(DeepAATModel model, torch::optim::Adam& optimizer, int step, double best_val,
                    const std::string& path) {
  WeightsMetadata metadata;
  metadata.train_step = step;
  SaveWeights(model, metadata, path);
  torch::save(optimizer, path + ".adam.tmp");
  std::filesystem::rename(path + ".adam.tmp", path + ".adam");
  std::ofstream(path + ".json") << nlohmann::json{
      {"step", step},
      {"best_val_loss", best_val}}.dump();
}

// The checkpoint's model, which must have the requested architecture; sets
// the step it was written at and its best validation loss.
DeepAATModel LoadCheckpointModel(const TrainOptions& options, const std::string& checkpoint,
                                 int* start_step, double* best_val) {
  WeightsMetadata metadata;
  DeepAATModel model = LoadWeights(checkpoint, &metadata);
  if (!(model->options() == options.model)) {
    throw Error(checkpoint + ": checkpoint architecture (" + model->options().Describe() +
                ") differs from the requested one (" + options.model.Describe() + ")");
  }
  *start_step = static_cast<int>(metadata.train_step);
  std::ifstream json_file(checkpoint + ".json");
  if (json_file) *best_val = nlohmann::json::parse(json_file).value("best_val_loss", *best_val);
  return model;
}

void LoadOptimizerState(const std::string& checkpoint, torch::optim::Adam* optimizer) {
  try {
    torch::load(*optimizer, checkpoint + ".adam");
  } catch (const c10::Error&) {
    throw Error(checkpoint + ".adam: missing or corrupt optimizer state");
  }
}

void LogModelSize(DeepAATModel model, const ModelOptions& options) {
  int64_t num_parameters = 0;
  for (const torch::Tensor& parameter : model->parameters()) num_parameters += parameter.numel();
  LOG(INFO) << "model: " << options.Describe() << ", " << num_parameters << " parameters";
}

// Fixed for the whole run (own generator, no augmentation) so that
// validation losses of different steps compare.
std::vector<TrainingSample> DrawValidationSamples(
    const TrainOptions& options, const std::vector<std::unique_ptr<TrainingBlock>>& val_blocks) {
  std::vector<TrainingSample> val_samples;
  std::mt19937_64 val_rng(options.seed ^ 0x9e3779b97f4a7c15ull);
  SampleOptions val_options = options.sample;
  val_options.augment = false;
  for (int i = 0; i < options.num_val_samples && !val_blocks.empty(); ++i) {
    val_samples.push_back(DrawSample(*val_blocks[i % val_blocks.size()], val_options, &val_rng));
  }
  return val_samples;
}

// Sets and returns the step's learning rate: lr * lr_decay^(step / lr_decay_steps).
double SetLearningRate(const TrainOptions& options, int step, torch::optim::Adam* optimizer) {
  const double lr =
      options.lr * std::pow(options.lr_decay, static_cast<double>(step) / options.lr_decay_steps);
  for (auto& group : optimizer->param_groups()) {
    static_cast<torch::optim::AdamOptions&>(group.options()).lr(lr);
  }
  return lr;
}

// One optimiser step on a sample of a random training block; logs its
// line and returns its total loss.
double TrainStep(const TrainOptions& options, int step,
                 const std::vector<std::unique_ptr<TrainingBlock>>& train_blocks,
                 std::mt19937_64* rng, DeepAATModel model, torch::optim::Adam* optimizer) {
  const Timer timer;
  const double lr = SetLearningRate(options, step, optimizer);
  const TrainingBlock& block =
      *train_blocks[std::uniform_int_distribution<size_t>(0, train_blocks.size() - 1)(*rng)];
  const TrainingSample sample = DrawSample(block, options.sample, rng);
  const double sample_seconds = timer.ElapsedSeconds();
  model->train();
  const ModelOutput output = model->forward(SampleInput(sample, options.measurement_noise));
  const LossTerms loss = ComputeLoss(output, sample, options.loss);
  if (!OptimizerStepIfFinite(loss.total, model, optimizer)) {
    LOG(WARNING) << "step " << step + 1 << "/" << options.num_steps
                 << ": non-finite loss or gradient (" << sample.input.NumCameras() << " images, "
                 << sample.input.NumObservations() << " observations): skipped, no weight changed";
  }
  Metrics metrics;
  metrics.Add(output, sample);
  const double seconds = timer.ElapsedSeconds();
  char line[320];
  std::snprintf(line, sizeof(line),
                "step %d/%d loss %.4f (bce %.4f rot %.4f pos %.4f) F1 %.3f (all-inlier %.3f) "
                "rot %.2f deg pos %.2f m (gps %.2f m) M %zu nnz %zu lr %.2e %.2f s/step "
                "(sample %.2f s)",
                step + 1, options.num_steps, loss.total.item<double>(), loss.bce, loss.rotation,
                loss.position, metrics.F1(), metrics.AllInlierF1(), metrics.RotationErrorDeg(),
                metrics.PositionError(), metrics.GpsError(), sample.input.NumCameras(),
                sample.input.NumObservations(), lr, seconds, sample_seconds);
  LOG(INFO) << line;
  return loss.total.item<double>();
}

// Scores the model after `step` steps (validation loss, or the training
// loss without a validation set), writes the weights if they are the best
// so far, and the checkpoint.
void ValidateAndSave(const TrainOptions& options, int step, double train_loss,
                     const std::vector<TrainingSample>& val_samples, const std::string& checkpoint,
                     DeepAATModel model, torch::optim::Adam* optimizer, double* best_val) {
  double score = train_loss;
  if (!val_samples.empty()) {
    const Validation validation = Validate(model, val_samples, options.loss);
    const Metrics& m = validation.metrics;
    char line[256];
    std::snprintf(line, sizeof(line),
                  "val step %d loss %.4f acc %.4f pre %.4f rec %.4f F1 %.4f (all-inlier %.4f) "
                  "rot %.2f deg pos %.2f m (gps %.2f m)",
                  step, validation.loss, m.Accuracy(), m.Precision(), m.Recall(), m.F1(),
                  m.AllInlierF1(), m.RotationErrorDeg(), m.PositionError(), m.GpsError());
    LOG(INFO) << line;
    score = validation.loss;
  }
  if (val_samples.empty() || score < *best_val) {
    *best_val = std::min(*best_val, score);
    SaveWeights(model, WeightsMetadata{kDefaultDescriptorScale, step}, options.output_path);
    LOG(INFO) << "wrote " << options.output_path << " (step " << step << ")";
  }
  SaveCheckpoint(model, *optimizer, step, *best_val, checkpoint);
}

}  // namespace

void Train(const TrainOptions& options) {
  if (options.train_dirs.empty()) throw Error("train: no --train blocks given");
  if (options.output_path.empty()) throw Error("train: --output_path is required");
  SetTorchThreads(options.num_threads);
  torch::manual_seed(options.seed);
  const std::string checkpoint =
      options.checkpoint_path.empty() ? options.output_path + ".ckpt" : options.checkpoint_path;

  // The model first, so that a bad checkpoint or --init_weights file fails
  // before minutes of block loading.
  DeepAATModel model(options.model);
  int start_step = 0;
  double best_val = std::numeric_limits<double>::infinity();
  if (options.resume) {
    model = LoadCheckpointModel(options, checkpoint, &start_step, &best_val);
  } else if (!options.init_weights.empty()) {
    // Read before the log line: a bad file throws, and a half-written line
    // would come before the error.
    const std::string taken = InitializeFromWeights(options.init_weights, model).Describe();
    LOG(INFO) << "init_weights " << options.init_weights << ": " << taken;
  }
  const auto train_blocks = LoadBlocks(options.train_dirs, options.block, "train");
  const auto val_blocks = LoadBlocks(options.val_dirs, options.block, "val");
  torch::optim::Adam optimizer(model->parameters(), torch::optim::AdamOptions(options.lr));
  if (options.resume) {
    LoadOptimizerState(checkpoint, &optimizer);
    LOG(INFO) << "resumed from " << checkpoint << " at step " << start_step;
  }
  LogModelSize(model, options.model);
  const std::vector<TrainingSample> val_samples = DrawValidationSamples(options, val_blocks);

  // A fine-tuning run scores its start, so the best-on-validation file is
  // never worse than the weights it started from.
  if (!options.resume && !options.init_weights.empty()) {
    ValidateAndSave(options, 0, std::numeric_limits<double>::infinity(), val_samples, checkpoint,
                    model, &optimizer, &best_val);
  }
  std::mt19937_64 rng(options.seed + static_cast<uint64_t>(start_step) * 7919);
  for (int step = start_step; step < options.num_steps; ++step) {
    const double train_loss = TrainStep(options, step, train_blocks, &rng, model, &optimizer);
    const bool last = step + 1 == options.num_steps;
    if ((step + 1) % options.val_every == 0 || last) {
      ValidateAndSave(options, step + 1, train_loss, val_samples, checkpoint, model, &optimizer,
                      &best_val);
    }
  }
}

}  // namespace deepaat
