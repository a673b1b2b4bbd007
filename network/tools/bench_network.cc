// deepaat_bench_network: the shipped (or given) weights on evaluation blocks
// (DIR/database.db + DIR/reference/) -- outlier Acc/Pre/Rec/F1, rotation and
// position error against the GPS error, inference time and peak memory per
// cluster -- and the forward time of the native and the libtorch pass on a
// synthetic 130-image cluster of a given size. Used by scripts/bench_network.sh; not part of the
// product CLI.
#include <sys/resource.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <memory>
#include <random>

#include "colmap_ext/util/error.h"
#include "colmap_ext/util/logging.h"
#include "colmap_ext/util/timer.h"
#include "network/native_network.h"
#include "network/tensors.h"
#include "network/torch_inference.h"
#include "network/torch_model.h"
#include "network/torch_threads.h"
#include "network/torch_weights.h"
#include "network/training.h"

namespace deepaat {
namespace {

double PeakRssMb() {
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line)) {
    if (line.rfind("VmHWM:", 0) == 0) return std::stod(line.substr(6)) / 1024.0;
  }
  return 0.0;
}

void ResetPeakRss() { std::ofstream("/proc/self/clear_refs") << "5"; }

// User + system CPU seconds of the process (wall time is meaningless on a
// machine shared with other jobs; CPU time / threads estimates an idle one).
double CpuSeconds() {
  rusage usage;
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_utime.tv_sec + usage.ru_stime.tv_sec +
         1e-6 * (usage.ru_utime.tv_usec + usage.ru_stime.tv_usec);
}

// Metrics of a prediction (scores, centres, rotations) against a sample.
Metrics Score(const ClusterPrediction& prediction, const TrainingSample& sample) {
  ModelOutput output;
  std::vector<float> logits;
  for (const float s : prediction.inlier_scores) {
    const float p = std::min(std::max(s, 1e-7f), 1.0f - 1e-7f);
    logits.push_back(std::log(p / (1 - p)));
  }
  output.logits = torch::tensor(logits);
  const int64_t m = static_cast<int64_t>(prediction.qvecs.size());
  output.quats = torch::empty({m, 4});
  output.offsets = torch::empty({m, 3});
  const GpsNormalization& g = sample.input.gps_normalization;
  for (int64_t j = 0; j < m; ++j) {
    for (int c = 0; c < 4; ++c) output.quats[j][c] = prediction.qvecs[j][c];
    const Eigen::Vector3d offset =
        g.Normalize(prediction.centers[j]) - g.Normalize(sample.input.gps_enu[j]);
    for (int c = 0; c < 3; ++c) output.offsets[j][c] = offset[c];
  }
  Metrics metrics;
  metrics.Add(output, sample, prediction.inlier_threshold);
  return metrics;
}

void PrintMetrics(const char* what, const Metrics& m) {
  std::printf(
      "%s acc %.4f pre %.4f rec %.4f F1 %.4f (all-inlier F1 %.4f, inliers %.1f%%) "
      "rot %.2f deg pos %.2f m gps %.2f m\n",
      what, m.Accuracy(), m.Precision(), m.Recall(), m.F1(), m.AllInlierF1(),
      100 * m.InlierFraction(), m.RotationErrorDeg(), m.PositionError(), m.GpsError());
}

void BenchBlock(const PoseNetwork& network, int num_threads, const std::string& dir,
                int num_clusters, const SampleOptions& sample_options, uint64_t seed) {
  const TrainingBlock block(dir, TrainingBlockOptions());
  std::mt19937_64 rng(seed);
  Metrics total;
  double max_seconds = 0, sum_seconds = 0, max_rss = 0;
  size_t max_nnz = 0;
  for (int c = 0; c < num_clusters; ++c) {
    const TrainingSample sample = DrawSample(block, sample_options, &rng);
    ResetPeakRss();
    const double rss_before = PeakRssMb();
    const Timer timer;
    const double cpu_start = CpuSeconds();
    const ClusterPrediction prediction = network.Predict(sample.input, num_threads);
    const double seconds = timer.ElapsedSeconds();
    const double cpu = CpuSeconds() - cpu_start;
    const double rss = PeakRssMb() - rss_before;
    const Metrics metrics = Score(prediction, sample);
    total.Add(metrics);
    std::printf(
        "  cluster %d: %zu images %zu points %zu observations, %.3f s (CPU %.3f s), peak +%.0f MB, "
        "F1 %.4f rot %.2f deg pos %.2f m gps %.2f m\n",
        c, sample.input.NumCameras(), sample.input.NumPoints(), sample.input.NumObservations(),
        seconds, cpu, rss, metrics.F1(), metrics.RotationErrorDeg(), metrics.PositionError(),
        metrics.GpsError());
    max_seconds = std::max(max_seconds, seconds);
    sum_seconds += seconds;
    max_rss = std::max(max_rss, rss);
    max_nnz = std::max(max_nnz, sample.input.NumObservations());
  }
  std::printf(
      "block %s (%s reference): %d clusters, inference mean %.3f s max %.3f s "
      "(max %zu observations), peak +%.0f MB\n",
      dir.c_str(), block.simulated() ? "simulated ENU" : "COLMAP, GPS-aligned", num_clusters,
      sum_seconds / num_clusters, max_seconds, max_nnz, max_rss);
  PrintMetrics("  total", total);
  std::fflush(stdout);
}

// A random 130-image cluster with `nnz` observations (~6 per point).
ClusterInput RandomCluster(int64_t nnz) {
  const int64_t m = 130, n = nnz / 6;
  std::mt19937_64 rng(0);
  std::normal_distribution<float> normal;
  ClusterInput input;
  for (int64_t j = 0; j < m; ++j) {
    input.image_indices.push_back(j);
    input.gps_enu.emplace_back(100 * normal(rng), 100 * normal(rng), 100 + normal(rng));
  }
  input.gps_normalization = ComputeGpsNormalization(input.gps_enu);
  for (int64_t p = 0; p < n; ++p) input.track_indices.push_back(p);
  for (int64_t i = 0; i < nnz; ++i) {
    input.observations.push_back(
        {static_cast<uint32_t>(rng() % m), static_cast<uint32_t>(rng() % n), 0, 0});
  }
  std::sort(input.observations.begin(), input.observations.end(),
            [](const ClusterObservation& a, const ClusterObservation& b) {
              return a.camera != b.camera ? a.camera < b.camera : a.point < b.point;
            });
  std::vector<uint8_t> descriptors;
  for (int64_t i = 0; i < nnz; ++i) {
    input.measurements.push_back(0.3f * normal(rng));
    input.measurements.push_back(0.3f * normal(rng));
    for (int c = 0; c < 128; ++c) descriptors.push_back(static_cast<uint8_t>(rng() % 256));
  }
  input.SetDescriptors(std::move(descriptors));
  return input;
}

struct Timing {
  double best = 1e9, sum = 0, cpu_best = 1e9, peak_mb = 0;
  void Print(const char* engine, int repeats) const {
    std::printf("  %-8s forward best %.3f s mean %.3f s, CPU time best %.3f s, peak +%.0f MB\n",
                engine, best, sum / repeats, cpu_best, peak_mb);
  }
};

void TimePredict(const PoseNetwork& network, const ClusterInput& input, int num_threads,
                 Timing* timing) {
  ResetPeakRss();
  const double rss_before = PeakRssMb();
  const Timer timer;
  const double cpu_start = CpuSeconds();
  network.Predict(input, num_threads);
  const double seconds = timer.ElapsedSeconds();
  timing->cpu_best = std::min(timing->cpu_best, CpuSeconds() - cpu_start);
  timing->best = std::min(timing->best, seconds);
  timing->sum += seconds;
  timing->peak_mb = std::max(timing->peak_mb, PeakRssMb() - rss_before);
}

// The native and the libtorch forward pass on the same random 130-image
// cluster and threads, interleaved run by run (the machine's speed drifts).
void BenchSpeed(const std::string& weights, int num_threads, int64_t nnz) {
  const ClusterInput input = RandomCluster(nnz);
  const NativeNetwork native(NetworkOptions{}, weights);
  const TorchNetwork torch_network(NetworkOptions{}, weights);
  // One untimed pass each: libtorch's first pass pays its allocator's
  // warm-up, which a mapper run pays once.
  native.Predict(input, num_threads);
  torch_network.Predict(input, num_threads);
  const int repeats = 5;
  Timing native_timing, torch_timing;
  for (int r = 0; r < repeats; ++r) {
    TimePredict(torch_network, input, num_threads, &torch_timing);
    TimePredict(native, input, num_threads, &native_timing);
  }
  std::printf("speed: %s, 130 images, %lld observations, %d threads, %d interleaved runs:\n",
              native.Describe().c_str(), static_cast<long long>(nnz), num_threads, repeats);
  torch_timing.Print("libtorch", repeats);
  native_timing.Print("native", repeats);
  std::printf("  native / libtorch: best %.2f, mean %.2f\n", native_timing.best / torch_timing.best,
              native_timing.sum / torch_timing.sum);
}

}  // namespace
}  // namespace deepaat

int main(int argc, char** argv) {
  deepaat::InitLogging(argv[0]);
  CLI::App app("DeepAAT network benchmark");
  std::string weights = deepaat::DefaultWeightsPath();
  std::vector<std::string> blocks;
  int num_clusters = 4, num_threads = 2;
  int64_t speed_observations = 0;
  uint64_t seed = 7;
  deepaat::SampleOptions sample_options;
  sample_options.augment = false;
  app.add_option("--weights", weights);
  app.add_option("--block", blocks)->expected(1, -1);
  app.add_option("--num_clusters", num_clusters);
  app.add_option("--min_images", sample_options.min_images);
  app.add_option("--max_images", sample_options.max_images);
  app.add_option("--num_threads", num_threads);
  app.add_option("--speed_observations", speed_observations, "0 = no speed test");
  app.add_option("--seed", seed);
  std::string engine = "native";
  app.add_option("--engine", engine, "Forward pass of the block metrics: native or torch");
  CLI11_PARSE(app, argc, argv);
  try {
    if (speed_observations > 0) deepaat::BenchSpeed(weights, num_threads, speed_observations);
    if (blocks.empty()) return 0;
    std::unique_ptr<deepaat::PoseNetwork> network;
    if (engine == "native") {
      network = std::make_unique<deepaat::NativeNetwork>(deepaat::NetworkOptions{0.5f}, weights);
    } else if (engine == "torch") {
      network = std::make_unique<deepaat::TorchNetwork>(deepaat::NetworkOptions{0.5f}, weights);
    } else {
      throw deepaat::Error("--engine must be native or torch, not " + engine);
    }
    for (const std::string& block : blocks) {
      deepaat::BenchBlock(*network, num_threads, block, num_clusters, sample_options, seed);
    }
  } catch (const deepaat::Error& error) {
    std::fprintf(stderr, "error: %s\n", error.what());
    return 1;
  }
  return 0;
}
