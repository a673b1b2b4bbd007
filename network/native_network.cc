#include "network/native_network.h"

#include <cblas.h>

#include <algorithm>
#include <cmath>
#include <mutex>

#include "colmap_ext/util/error.h"
#include "colmap_ext/util/threading.h"
#include "network/blas_threads.h"
#include "network/native_ops.h"

namespace deepaat {

using native::Dense;
using native::Matrix;
using native::Rows;
using native::Segments;

namespace native {

// y = (A x + B mean_cams(x) + C mean_points(x) + D mean_all(x)) / 4.
struct PeLayer {
  Dense a, b, c, d;
};

struct ResidualBlock {
  PeLayer pel1, pel2;
  bool has_skip = false;
  Dense skip;
};

}  // namespace native

using native::PeLayer;
using Layers = NativeNetwork::Layers;
using native::ResidualBlock;

struct NativeNetwork::Layers {
  Dense embed_gps, embed_des;
  std::vector<ResidualBlock> blocks;
  Dense head1, head2, head3, rot1, rot2, pos_gps, pos1, pos2;
};

namespace {

PeLayer TakePeLayer(const WeightsFile& weights, const std::string& name) {
  return {native::TakeDense(weights, name + ".a"), native::TakeDense(weights, name + ".b"),
          native::TakeDense(weights, name + ".c"), native::TakeDense(weights, name + ".d")};
}

// 2^l pi for l < levels, as float.
std::vector<float> EncodingScales(int64_t levels) {
  std::vector<float> scales(levels);
  for (int64_t l = 0; l < levels; ++l) {
    scales[l] = static_cast<float>(std::pow(2.0, static_cast<double>(l)) * M_PI);
  }
  return scales;
}

// eps(x) = [x, sin(2^l pi x), cos(2^l pi x)]_{l<L} of `columns` values,
// laid out as libtorch's cat of whole column groups; scales from
// EncodingScales(L).
void PositionalEncoding(const float* x, int columns, const std::vector<float>& scales, float* out) {
  std::copy(x, x + columns, out);
  for (size_t l = 0; l < scales.size(); ++l) {
    const float scale = scales[l];
    float* sines = out + columns * (1 + 2 * l);
    float* cosines = sines + columns;
    for (int c = 0; c < columns; ++c) {
      sines[c] = std::sin(x[c] * scale);
      cosines[c] = std::cos(x[c] * scale);
    }
  }
}

}  // namespace

// The large matrices of a pass, kept between passes (NativeNetwork's pool).
struct NativeNetwork::Buffers {
  native::Buffer x, y;                       // [nnz, max channels]
  native::Buffer point_means, camera_means;  // [N | M, max channels]
};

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

// Everything one forward pass works in: views of reused buffers, two
// [nnz x channels] matrices (the layers run in place where they can).
struct Workspace {
  const ModelOptions& options;
  const Segments cameras, points;
  ThreadTeam& team;
  Rows x, y;                         // [nnz, max channels]
  Rows point_means, camera_means;    // [N | M, max channels]

  Workspace(const ModelOptions& model, const ClusterInput& input, ThreadTeam& threads,
            NativeNetwork::Buffers& buffers)
      : options(model),
        cameras(RowSegments(input, /*by_camera=*/true), input.NumCameras()),
        points(RowSegments(input, /*by_camera=*/false), input.NumPoints()),
        team(threads) {
    const int64_t n = input.NumObservations();
    const int64_t channels = std::max(model.InputChannels(), model.width);
    x = buffers.x.Shape(n, channels);
    y = buffers.y.Shape(n, channels);
    point_means = buffers.point_means.Shape(input.NumPoints(), channels);
    camera_means = buffers.camera_means.Shape(input.NumCameras(), channels);
  }

  static std::vector<uint32_t> RowSegments(const ClusterInput& input, bool by_camera) {
    std::vector<uint32_t> segment(input.NumObservations());
    for (size_t i = 0; i < segment.size(); ++i) {
      segment[i] = by_camera ? input.observations[i].camera : input.observations[i].point;
    }
    return segment;
  }

  // Observation-wise: out[i] = (a[i] + per_point[point of i] +
  // per_camera[camera of i] + global) / 4 for rows i in [begin, end), a
  // holding those rows' A x.
  // `sums` (may be null): the output rows' column sums are added to it.
  void CombineTerms(const Rows& a, int64_t begin, int64_t end, const Rows& per_point,
                    const Rows& per_camera, const std::vector<float>& global, const Rows& out,
                    float* sums) const {
    for (int64_t r = begin; r < end; ++r) {
      const float* term = a.Row(r - begin);
      float* to = out.Row(r);
      const float* camera = per_camera.Row(cameras.index[r]);
      const float* point = per_point.Row(points.index[r]);
      for (int64_t c = 0; c < out.cols; ++c) {
        to[c] = (term[c] + point[c] + camera[c] + global[c]) * 0.25f;
      }
      if (sums != nullptr) {
        for (int64_t c = 0; c < out.cols; ++c) sums[c] += to[c];
      }
    }
  }

  // The mean of all rows, from the camera means (every row has one camera).
  std::vector<double> GlobalMean(const Rows& camera_mean) const {
    std::vector<double> mean(camera_mean.cols, 0.0);
    for (size_t m = 0; m < cameras.NumSegments(); ++m) {
      const double count = cameras.offsets[m + 1] - cameras.offsets[m];
      for (int64_t c = 0; c < camera_mean.cols; ++c) mean[c] += count * camera_mean.Row(m)[c];
    }
    const double n = std::max<size_t>(1, cameras.index.size());
    for (double& value : mean) value /= n;
    return mean;
  }

  // x[:, 0:E] = des W_des^T + b_des (+ eps(gps) W_gps^T of the row's
  // camera); x[:, E:E+2pe] = eps(measurement).
  void Embed(const ClusterInput& input, const Dense& embed_des, const Dense& embed_gps,
             float descriptor_scale, Matrix& gps) {
    const int64_t e = options.embed_width, pe = options.EncodedChannels();
    const std::vector<float> scales = EncodingScales(options.pe_levels);
    const Rows embed = x.Columns(0, e);
    if (options.use_descriptors) {
      EmbedDescriptors(input, embed_des, descriptor_scale, embed);
    } else {
      for (int64_t r = 0; r < embed.rows; ++r) {
        std::copy(embed_des.bias.begin(), embed_des.bias.end(), embed.Row(r));
      }
    }
    // Without GPS the camera term stays zero.
    const Rows camera_embed = camera_means.Columns(0, e);
    for (int64_t j = 0; j < camera_embed.rows; ++j) {
      std::fill_n(camera_embed.Row(j), e, 0.0f);
    }
    if (options.use_gps) {
      Matrix encoded(gps.rows, 3 * pe);
      for (int64_t j = 0; j < gps.rows; ++j) {
        PositionalEncoding(gps.View().Row(j), 3, scales, encoded.View().Row(j));
      }
      native::ApplyDenseSerial(encoded.View(), embed_gps, false, camera_embed);
    }
    team.ParallelFor(input.NumObservations(), [&](size_t begin, size_t end) {
      for (size_t r = begin; r < end; ++r) {
        float* to = embed.Row(r);
        const float* camera = camera_embed.Row(cameras.index[r]);
        for (int64_t c = 0; c < e; ++c) to[c] += camera[c];
        PositionalEncoding(&input.measurements[2 * r], 2, scales, x.Row(r) + e);
      }
    });
  }

  // des W^T + b, the uint8 descriptors converted a block of rows at a time.
  void EmbedDescriptors(const ClusterInput& input, const Dense& layer, float scale,
                        const Rows& out) const {
    team.ParallelFor(input.NumObservations(), [&](size_t begin, size_t end) {
      constexpr int64_t kBlock = 256;
      std::vector<float> block(kBlock * 128);
      for (size_t first = begin; first < end; first += kBlock) {
        const int64_t rows = std::min<int64_t>(kBlock, end - first);
        for (int64_t r = 0; r < rows; ++r) {
          const uint8_t* from = input.Descriptor(first + r);
          float* to = &block[128 * r];
          for (int c = 0; c < 128; ++c) to[c] = static_cast<float>(from[c]) * scale;
        }
        const Rows des{block.data(), rows, 128, 128};
        native::ApplyDenseSerial(des, layer, true, out.RowRange(first, rows));
      }
    });
  }

  // The view-geometry channels into x[:, E+2pe : +6]: K^-1 coordinates
  // times the normalised GPS vector from the row's camera to the mean GPS
  // of its track's cameras, over the RMS of all. Returns their camera means,
  // and with camera_moments the camera means of the K^-1 coordinates and of
  // that vector (over its own RMS) in `moments` ([M, 5]).
  Matrix ViewGeometry(const ClusterInput& input, const Matrix& gps, Matrix* moments) {
    const int64_t n = input.NumObservations();
    const Rows channels = x.Columns(options.embed_width + 2 * options.EncodedChannels(), 6);
    // Each row's camera GPS, to average it by point with SegmentMean; then
    // (with camera_moments) the row's moment channels beside it.
    const Rows camera_gps = y.Columns(0, 3);
    const Rows row_moments = y.Columns(3, 5);
    team.ParallelFor(n, [&](size_t begin, size_t end) {
      for (size_t r = begin; r < end; ++r) {
        std::copy_n(&gps.values[3 * cameras.index[r]], 3, camera_gps.Row(r));
      }
    });
    const Rows track_gps = point_means.Columns(0, 3);
    native::SegmentMean(camera_gps, points, team, track_gps);
    const bool with_moments = options.camera_moments;
    std::vector<double> sum_squares(team.size(), 0.0);  // per chunk, added in order
    std::vector<double> toward_squares(team.size(), 0.0);
    team.ParallelForChunks(n, [&](int chunk, size_t begin, size_t end) {
      double sum = 0, toward_sum = 0;
      for (size_t r = begin; r < end; ++r) {
        const float* camera = camera_gps.Row(r);
        const float* track = track_gps.Row(points.index[r]);
        float* to = channels.Row(r);
        for (int a = 0; a < 2; ++a) {
          for (int b = 0; b < 3; ++b) {
            to[3 * a + b] = input.measurements[2 * r + a] * (track[b] - camera[b]);
            sum += static_cast<double>(to[3 * a + b]) * to[3 * a + b];
          }
        }
        if (!with_moments) continue;
        float* moment = row_moments.Row(r);
        moment[0] = input.measurements[2 * r];
        moment[1] = input.measurements[2 * r + 1];
        for (int b = 0; b < 3; ++b) {
          moment[2 + b] = track[b] - camera[b];
          toward_sum += static_cast<double>(moment[2 + b]) * moment[2 + b];
        }
      }
      sum_squares[chunk] = sum;
      toward_squares[chunk] = toward_sum;
    });
    const auto rms_of = [n](const std::vector<double>& sums, int64_t channels_per_row) {
      double total = 0;
      for (const double sum : sums) total += sum;
      return static_cast<float>(std::sqrt(total / std::max<int64_t>(1, channels_per_row * n))) +
             1e-12f;
    };
    const float rms = rms_of(sum_squares, 6);
    team.ParallelFor(n, [&](size_t begin, size_t end) {
      for (size_t r = begin; r < end; ++r) {
        for (int k = 0; k < 6; ++k) channels.Row(r)[k] /= rms;
      }
    });
    if (with_moments) {
      *moments = Matrix(input.NumCameras(), 5);
      native::SegmentMean(row_moments, cameras, team, moments->View());
      const float toward_rms = rms_of(toward_squares, 3);
      for (int64_t j = 0; j < moments->rows; ++j) {
        for (int k = 2; k < 5; ++k) moments->Row(j)[k] /= toward_rms;
      }
    }
    Matrix means(input.NumCameras(), 6);
    native::SegmentMean(channels, cameras, team, means.View());
    return means;
  }

  // The four terms are rounded and summed in libtorch's order,
  // ((A x + a) + (B p + b) + (C c + c') + (D g + d)) / 4 (the norm after
  // the layer magnifies rounding where a channel's offset is large against
  // its spread). out may be in itself: the means are taken first, and each
  // block of rows is written after its A x is. `pending` (may be null): the
  // standardisation `in` still needs, done as the point means visit its
  // rows. `out_sums` (may be null): the norm's first sums of out, taken as
  // the rows are written where the team's chunks are the norm's (else left
  // empty).
  void PermutationEquivariantLayer(const Rows& in, const PeLayer& layer, const Rows& out,
                                   const native::Standardization* pending,
                                   native::ChunkSums* out_sums) {
    const Rows point_mean = point_means.Columns(0, in.cols);
    const Rows camera_mean = camera_means.Columns(0, in.cols);
    if (pending != nullptr) {
      native::StandardizeSegmentMean(in, *pending, points, team, point_mean);
    } else {
      native::SegmentMean(in, points, team, point_mean);
    }
    native::SegmentMean(in, cameras, team, camera_mean);
    const std::vector<double> global = GlobalMean(camera_mean);
    // The means are taken before the maps (exact: they are affine); each
    // map's output replaces its means.
    const Rows point_term = point_means.Columns(0, out.cols);
    const Rows camera_term = camera_means.Columns(0, out.cols);
    native::ApplyDenseInPlace(point_mean, layer.b, team, point_term);
    native::ApplyDenseInPlace(camera_mean, layer.c, team, camera_term);
    std::vector<float> global_row(global.begin(), global.end()), global_term(out.cols);
    native::ApplyDenseSerial(Rows{global_row.data(), 1, in.cols, in.cols}, layer.d, true,
                       Rows{global_term.data(), 1, out.cols, out.cols});
    native::ChunkSums* sums = nullptr;
    if (out_sums != nullptr) {
      out_sums->clear();
      const native::StatsChunks chunks = native::StatsChunking(out.rows, team);
      if (ParallelForThreads(out.rows, team.size()) == static_cast<size_t>(chunks.count)) {
        out_sums->assign(chunks.count * out.cols, 0.0f);
        sums = out_sums;
      }
    }
    native::ApplyDenseBlocks(
        in, layer.a, team, [&](int chunk, int64_t begin, int64_t end, const Rows& block) {
          CombineTerms(block, begin, end, point_term, camera_term, global_term, out,
                       sums != nullptr ? &(*sums)[chunk * out.cols] : nullptr);
        });
  }

  // The norm of rows whose first sums may have been taken (`sums` not empty).
  native::ChannelStats Stats(const Rows& rows, const native::ChunkSums& sums) const {
    return native::ComputeChannelStats(rows, team, sums.empty() ? nullptr : &sums);
  }

  // PEL -> Norm -> ReLU -> PEL -> Norm, + skip (identity, or Linear + Norm),
  // -> ReLU; x (in channels) -> x (width channels), y the scratch. Each
  // norm's first sums are taken as its layer writes the rows, and its
  // standardisation is done by the next pass over them (pel2's point means,
  // the final add), bit for bit as standardising in a pass of its own.
  void Residual(const ResidualBlock& block, int64_t in_channels) {
    const int64_t w = options.width;
    const Rows in = x.Columns(0, in_channels);
    const Rows h = y.Columns(0, w);
    native::ChunkSums sums;
    PermutationEquivariantLayer(in, block.pel1, h, nullptr, &sums);
    const native::Standardization norm1(Stats(h, sums), /*relu=*/true);
    PermutationEquivariantLayer(h, block.pel2, h, &norm1, &sums);
    const native::Standardization norm2(Stats(h, sums), /*relu=*/false);
    if (block.has_skip) {
      // The skip's output replaces its input (x holds max channels).
      const Rows skip = x.Columns(0, w);
      native::ApplyDenseInPlace(in, block.skip, team, skip);
      const native::Standardization skip_norm(native::ComputeChannelStats(skip, team), false);
      native::AddRelu(h, skip, team, &norm2, &skip_norm);
    } else {
      native::AddRelu(h, in, team, &norm2);
    }
    std::swap(x, y);
  }

  // [rows - mean of its point's rows, rows - mean of its camera's rows],
  // then ReLU: in (d channels) -> out (2d channels).
  void ContextNormRelu(const Rows& in, const Rows& out) {
    const Rows point_mean = point_means.Columns(0, in.cols);
    const Rows camera_mean = camera_means.Columns(0, in.cols);
    native::SegmentMean(in, points, team, point_mean);
    native::SegmentMean(in, cameras, team, camera_mean);
    const int64_t d = in.cols;
    team.ParallelFor(in.rows, [&](size_t begin, size_t end) {
      for (size_t r = begin; r < end; ++r) {
        const float* row = in.Row(r);
        const float* point = point_mean.Row(points.index[r]);
        const float* camera = camera_mean.Row(cameras.index[r]);
        float* to = out.Row(r);
        for (int64_t c = 0; c < d; ++c) {
          to[c] = std::max(row[c] - point[c], 0.0f);
          to[d + c] = std::max(row[c] - camera[c], 0.0f);
        }
      }
    });
  }
};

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

}  // namespace

NativeNetwork::NativeNetwork(const NetworkOptions& options, const std::string& weights_path)
    : NativeNetwork(options, ReadWeightsFile(weights_path)) {}

NativeNetwork::NativeNetwork(const NetworkOptions& options, const WeightsFile& weights)
    : options_(options),
      architecture_(weights.architecture),
      descriptor_scale_(static_cast<float>(weights.descriptor_scale)) {
  auto layers = std::make_unique<Layers>();
  layers->embed_gps = native::TakeDense(weights, "embed_gps");
  layers->embed_des = native::TakeDense(weights, "embed_des");
  int64_t in = architecture_.InputChannels();
  for (int64_t i = 0; i < architecture_.depth; ++i) {
    const std::string name = "blocks." + std::to_string(i);
    ResidualBlock block;
    block.pel1 = TakePeLayer(weights, name + ".pel1");
    block.pel2 = TakePeLayer(weights, name + ".pel2");
    block.has_skip = in != architecture_.width;
    if (block.has_skip) block.skip = native::TakeDense(weights, name + ".skip");
    layers->blocks.push_back(std::move(block));
    in = architecture_.width;
  }
  for (auto [layer, name] : {std::pair{&layers->head1, "head1"}, {&layers->head2, "head2"},
                             {&layers->head3, "head3"}, {&layers->rot1, "rot1"},
                             {&layers->rot2, "rot2"}, {&layers->pos_gps, "pos_gps"},
                             {&layers->pos1, "pos1"}, {&layers->pos2, "pos2"}}) {
    *layer = native::TakeDense(weights, name);
  }
  layers_ = std::move(layers);
  pool_ = std::make_unique<BufferPool>();
}

NativeNetwork::~NativeNetwork() = default;

std::string NativeNetwork::Describe() const { return architecture_.Describe(); }

namespace {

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
  native::ApplyDense(normalized, layers.head3, work.team,
                     Rows{logits.data(), work.x.rows, 1, 1});
  return logits;
}

// Pose decoder on the camera means of the features (`pooled`, [M, w]).
void DecodePoses(const Layers& layers, const ModelOptions& options, Matrix& pooled,
                 const Matrix& camera_geometry, const Matrix& camera_moments, Matrix& gps,
                 NativeOutput* output) {
  const int64_t w = options.width, h = w / 2, geometry = options.GeometryChannels();
  const int64_t moments = options.MomentChannels();
  const int64_t m = pooled.rows;
  Matrix rotation_in(m, options.RotationInputs()), position_in(m, w + h);
  for (int64_t j = 0; j < m; ++j) {
    std::copy_n(pooled.Row(j), w, rotation_in.Row(j));
    std::copy_n(pooled.Row(j), w, position_in.Row(j));
    if (geometry > 0) std::copy_n(camera_geometry.values.data() + j * geometry, geometry, rotation_in.Row(j) + w);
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
  native::ApplyDenseSerial(gps.View(), layers.pos_gps, true, position_in.Columns(w, h));
  // Mean-free offsets: images fix the cluster's shape, not where it sits.
  output->offsets = Mlp(position_in, layers.pos1, layers.pos2).values;
  for (int c = 0; c < 3; ++c) {
    double mean = 0;
    for (int64_t j = 0; j < m; ++j) mean += output->offsets[3 * j + c];
    mean /= std::max<int64_t>(1, m);
    for (int64_t j = 0; j < m; ++j) output->offsets[3 * j + c] -= static_cast<float>(mean);
  }
}

}  // namespace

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
    for (const ResidualBlock& block : layers.blocks) {
      work.Residual(block, in);
      in = options.width;
    }
    Matrix pooled(input.NumCameras(), options.width);
    native::SegmentMean(work.x.Columns(0, options.width), work.cameras, team, pooled.View());
    output.logits = OutlierLogits(layers, options.width, work);
    DecodePoses(layers, options, pooled, camera_geometry, camera_moments, gps, &output);
  }
  pool_->Release(std::move(buffers));
  return output;
}

ClusterPrediction NativeNetwork::Predict(const ClusterInput& input, int num_threads) const {
  const NativeOutput output = Forward(input, num_threads);
  std::vector<float> scores(output.logits.size());
  for (size_t i = 0; i < scores.size(); ++i) scores[i] = 1.0f / (1.0f + std::exp(-output.logits[i]));
  const bool six_d = architecture_.rotation_output == RotationOutput::kSixD;
  return MakeClusterPrediction(input, options_, std::move(scores), architecture_.rotation_output,
                               six_d ? output.six_d : output.quats, output.offsets);
}

}  // namespace deepaat
