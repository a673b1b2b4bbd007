#include "network/native_network.h"

#include <algorithm>
#include <cmath>
#include <mutex>

#include "colmap_ext/util/threading.h"
#include "network/blas_threads.h"
#include "network/native_layers.h"
#include "network/native_ops.h"

namespace deepaat {

using native::Dense;
using native::Matrix;
using native::Rows;
using native::Workspace;
using Layers = NativeNetwork::Layers;

// The buffers of the passes: a pass borrows a set (or makes one) and gives
// it back for the next; the last pass running frees them all, so they live
// while passes run (pose initialisation), not through the BA after it.
class NativeNetwork::BufferPool {
 public:
  std::unique_ptr<Buffers> Acquire() {
    std::lock_guard<std::mutex> lock(mutex_);
    ++active_;
    if (idle_.empty()) return std::make_unique<Buffers>();
    std::unique_ptr<Buffers> buffers = std::move(idle_.back());
    idle_.pop_back();
    return buffers;
  }
  void Release(std::unique_ptr<Buffers> buffers) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (--active_ == 0) {
      idle_.clear();
    } else {
      idle_.push_back(std::move(buffers));
    }
  }

 private:
  std::mutex mutex_;
  std::vector<std::unique_ptr<Buffers>> idle_;
  int active_ = 0;
};

namespace {

Matrix NormalizedGps(const ClusterInput& input) {
  Matrix gps(input.NumCameras(), 3);
  for (size_t j = 0; j < input.NumCameras(); ++j) {
    const Eigen::Vector3d normalized = input.gps_normalization.Normalize(input.gps_enu[j]);
    for (int c = 0; c < 3; ++c) gps.values[3 * j + c] = static_cast<float>(normalized[c]);
  }
  return gps;
}

// second(ReLU(first(x))) on a few rows (cameras).
Matrix Mlp(Matrix& x, const Dense& first, const Dense& second) {
  Matrix hidden(x.rows, first.out), out(x.rows, second.out);
  native::ApplyDenseSerial(x.View(), first, true, hidden.View());
  native::Relu(hidden.View());
  native::ApplyDenseSerial(hidden.View(), second, true, out.View());
  return out;
}

// Outlier head: Proj -> CN -> ReLU -> Proj -> CN -> ReLU -> Proj on the
// features in x (overwritten).
std::vector<float> OutlierLogits(const Layers& layers, int64_t width, Workspace& work) {
  const int64_t h = width / 2;
  const Rows head = work.y.Columns(0, h), normalized = work.x.Columns(0, 2 * h);
  native::ApplyDense(work.x.Columns(0, width), layers.head1, work.team, head);
  work.ContextNormRelu(head, normalized);
  native::ApplyDense(normalized, layers.head2, work.team, head);
  work.ContextNormRelu(head, normalized);
  std::vector<float> logits(work.x.rows);
  native::ApplyDense(normalized, layers.head3, work.team, Rows{logits.data(), work.x.rows, 1, 1});
  return logits;
}

// Rotation head on [pooled features, view-geometry means, moments] per
// camera: unit quaternions, or the raw 6-D values.
void DecodeRotations(const Layers& layers, const ModelOptions& options, Matrix& pooled,
                     const Matrix& camera_geometry, const Matrix& camera_moments,
                     NativeOutput* output) {
  const int64_t w = options.width, geometry = options.GeometryChannels();
  const int64_t moments = options.MomentChannels();
  Matrix rotation_in(pooled.rows, options.RotationInputs());
  for (int64_t j = 0; j < pooled.rows; ++j) {
    std::copy_n(pooled.Row(j), w, rotation_in.Row(j));
    if (geometry > 0) {
      std::copy_n(camera_geometry.values.data() + j * geometry, geometry, rotation_in.Row(j) + w);
    }
    if (moments > 0) {
      std::copy_n(camera_moments.values.data() + j * moments, moments,
                  rotation_in.Row(j) + w + geometry);
    }
  }
  output->quats = Mlp(rotation_in, layers.rot1, layers.rot2).values;
  // Hook of the 6-D rotation head (rotation_representation.h): its raw
  // values are the output; Gram-Schmidt happens in MakeClusterPrediction.
  if (options.rotation_output == RotationOutput::kSixD) output->six_d.swap(output->quats);
  for (size_t j = 0; j < output->quats.size() / 4; ++j) {
    float* q = &output->quats[4 * j];
    const float norm = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    for (int c = 0; c < 4; ++c) q[c] /= std::max(norm, 1e-12f);
  }
}

// Position head on [pooled features, pos_gps(gps)] per camera: mean-free
// offsets (images fix the cluster's shape, not where it sits).
std::vector<float> DecodeOffsets(const Layers& layers, int64_t width, Matrix& pooled, Matrix& gps) {
  const int64_t w = width, h = w / 2, m = pooled.rows;
  Matrix position_in(m, w + h);
  for (int64_t j = 0; j < m; ++j) std::copy_n(pooled.Row(j), w, position_in.Row(j));
  native::ApplyDenseSerial(gps.View(), layers.pos_gps, true, position_in.Columns(w, h));
  std::vector<float> offsets = Mlp(position_in, layers.pos1, layers.pos2).values;
  for (int c = 0; c < 3; ++c) {
    double mean = 0;
    for (int64_t j = 0; j < m; ++j) mean += offsets[3 * j + c];
    mean /= std::max<int64_t>(1, m);
    for (int64_t j = 0; j < m; ++j) offsets[3 * j + c] -= static_cast<float>(mean);
  }
  return offsets;
}

}  // namespace

NativeNetwork::NativeNetwork(const NetworkOptions& options, const std::string& weights_path)
    : NativeNetwork(options, ReadWeightsFile(weights_path)) {}

NativeNetwork::NativeNetwork(const NetworkOptions& options, const WeightsFile& weights)
    : options_(options),
      architecture_(weights.architecture),
      descriptor_scale_(static_cast<float>(weights.descriptor_scale)),
      layers_(std::make_unique<const Layers>(TakeLayers(weights))),
      pool_(std::make_unique<BufferPool>()) {}

NativeNetwork::~NativeNetwork() = default;

std::string NativeNetwork::Describe() const { return architecture_.Describe(); }

NativeOutput NativeNetwork::Forward(const ClusterInput& input, int num_threads) const {
  UseSingleThreadedBlas();  // the threads are ours: one sgemm per row block each
  const ModelOptions& options = architecture_;
  const Layers& layers = *layers_;
  std::unique_ptr<Buffers> buffers = pool_->Acquire();
  NativeOutput output;
  {
    ThreadTeam team(num_threads);
    Workspace work(options, input, team, *buffers);
    Matrix gps = NormalizedGps(input);
    work.Embed(input, layers.embed_des, layers.embed_gps, descriptor_scale_, gps);
    Matrix camera_geometry;  // [M, 6]: the camera mean of the view-geometry channels
    Matrix camera_moments;   // [M, 5] with camera_moments
    if (options.GeometryChannels() > 0) {
      camera_geometry = work.ViewGeometry(input, gps, &camera_moments);
    }
    int64_t in = options.InputChannels();
    for (const native::ResidualBlock& block : layers.blocks) {
      work.Residual(block, in);
      in = options.width;
    }
    Matrix pooled(input.NumCameras(), options.width);
    native::SegmentMean(work.x.Columns(0, options.width), work.cameras, team, pooled.View());
    output.logits = OutlierLogits(layers, options.width, work);
    DecodeRotations(layers, options, pooled, camera_geometry, camera_moments, &output);
    output.offsets = DecodeOffsets(layers, options.width, pooled, gps);
  }
  pool_->Release(std::move(buffers));
  return output;
}

ClusterPrediction NativeNetwork::Predict(const ClusterInput& input, int num_threads) const {
  const NativeOutput output = Forward(input, num_threads);
  std::vector<float> scores(output.logits.size());
  for (size_t i = 0; i < scores.size(); ++i)
    scores[i] = 1.0f / (1.0f + std::exp(-output.logits[i]));
  const bool six_d = architecture_.rotation_output == RotationOutput::kSixD;
  return MakeClusterPrediction(input, options_, std::move(scores), architecture_.rotation_output,
                               six_d ? output.six_d : output.quats, output.offsets);
}

}  // namespace deepaat
