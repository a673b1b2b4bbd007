#include "network/native_layers.h"

#include <algorithm>
#include <cmath>

namespace deepaat {
namespace {

using native::PeLayer;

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

std::vector<uint32_t> RowSegments(const ClusterInput& input, bool by_camera) {
  std::vector<uint32_t> segment(input.NumObservations());
  for (size_t i = 0; i < segment.size(); ++i) {
    segment[i] = by_camera ? input.observations[i].camera : input.observations[i].point;
  }
  return segment;
}

// sqrt(sum of squares / count) + 1e-12 from per-chunk sums added in order.
float RootMeanSquare(const std::vector<double>& chunk_sums, int64_t count) {
  double total = 0;
  for (const double sum : chunk_sums) total += sum;
  return static_cast<float>(std::sqrt(total / std::max<int64_t>(1, count))) + 1e-12f;
}

}  // namespace

NativeNetwork::Layers TakeLayers(const WeightsFile& weights) {
  const ModelOptions& architecture = weights.architecture;
  NativeNetwork::Layers layers;
  layers.embed_gps = native::TakeDense(weights, "embed_gps");
  layers.embed_des = native::TakeDense(weights, "embed_des");
  int64_t in = architecture.InputChannels();
  for (int64_t i = 0; i < architecture.depth; ++i) {
    const std::string name = "blocks." + std::to_string(i);
    native::ResidualBlock block;
    block.pel1 = TakePeLayer(weights, name + ".pel1");
    block.pel2 = TakePeLayer(weights, name + ".pel2");
    block.has_skip = in != architecture.width;
    if (block.has_skip) block.skip = native::TakeDense(weights, name + ".skip");
    layers.blocks.push_back(std::move(block));
    in = architecture.width;
  }
  for (auto [layer, name] : {std::pair{&layers.head1, "head1"},
                             {&layers.head2, "head2"},
                             {&layers.head3, "head3"},
                             {&layers.rot1, "rot1"},
                             {&layers.rot2, "rot2"},
                             {&layers.pos_gps, "pos_gps"},
                             {&layers.pos1, "pos1"},
                             {&layers.pos2, "pos2"}}) {
    *layer = native::TakeDense(weights, name);
  }
  return layers;
}

namespace native {

Workspace::Workspace(const ModelOptions& model, const ClusterInput& input, ThreadTeam& threads,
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

void Workspace::Embed(const ClusterInput& input, const Dense& embed_des, const Dense& embed_gps,
                      float descriptor_scale, Matrix& gps) {
  const int64_t e = options.embed_width;
  const std::vector<float> scales = EncodingScales(options.pe_levels);
  const Rows embed = x.Columns(0, e);
  if (options.use_descriptors) {
    EmbedDescriptors(input, embed_des, descriptor_scale, embed);
  } else {
    for (int64_t r = 0; r < embed.rows; ++r) {
      std::copy(embed_des.bias.begin(), embed_des.bias.end(), embed.Row(r));
    }
  }
  const Rows camera_embed = EmbedGps(gps, embed_gps, scales);
  team.ParallelFor(input.NumObservations(), [&](size_t begin, size_t end) {
    for (size_t r = begin; r < end; ++r) {
      float* to = embed.Row(r);
      const float* camera = camera_embed.Row(cameras.index[r]);
      for (int64_t c = 0; c < e; ++c) to[c] += camera[c];
      PositionalEncoding(&input.measurements[2 * r], 2, scales, x.Row(r) + e);
    }
  });
}

void Workspace::EmbedDescriptors(const ClusterInput& input, const Dense& layer, float scale,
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
      ApplyDenseSerial(des, layer, true, out.RowRange(first, rows));
    }
  });
}

Rows Workspace::EmbedGps(Matrix& gps, const Dense& embed_gps, const std::vector<float>& scales) {
  const int64_t e = options.embed_width, pe = options.EncodedChannels();
  const Rows camera_embed = camera_means.Columns(0, e);
  for (int64_t j = 0; j < camera_embed.rows; ++j) {
    std::fill_n(camera_embed.Row(j), e, 0.0f);
  }
  if (options.use_gps) {
    Matrix encoded(gps.rows, 3 * pe);
    for (int64_t j = 0; j < gps.rows; ++j) {
      PositionalEncoding(gps.View().Row(j), 3, scales, encoded.View().Row(j));
    }
    ApplyDenseSerial(encoded.View(), embed_gps, false, camera_embed);
  }
  return camera_embed;
}

Matrix Workspace::ViewGeometry(const ClusterInput& input, const Matrix& gps, Matrix* moments) {
  const int64_t n = input.NumObservations();
  const Rows channels = x.Columns(options.embed_width + 2 * options.EncodedChannels(), 6);
  // Each row's camera GPS, to average it by point; then (with
  // camera_moments) the row's moment channels beside it.
  const Rows camera_gps = y.Columns(0, 3);
  const Rows row_moments = y.Columns(3, 5);
  const Rows track_gps = TrackGps(gps, camera_gps);
  const SquareSums sums = ViewGeometryRows(input, camera_gps, track_gps, channels, row_moments);
  const float rms = RootMeanSquare(sums.channels, 6 * n);
  team.ParallelFor(n, [&](size_t begin, size_t end) {
    for (size_t r = begin; r < end; ++r) {
      for (int k = 0; k < 6; ++k) channels.Row(r)[k] /= rms;
    }
  });
  if (options.camera_moments) {
    *moments = CameraMoments(row_moments, input.NumCameras(), RootMeanSquare(sums.toward, 3 * n));
  }
  Matrix means(input.NumCameras(), 6);
  SegmentMean(channels, cameras, team, means.View());
  return means;
}

Rows Workspace::TrackGps(const Matrix& gps, const Rows& camera_gps) {
  team.ParallelFor(camera_gps.rows, [&](size_t begin, size_t end) {
    for (size_t r = begin; r < end; ++r) {
      std::copy_n(&gps.values[3 * cameras.index[r]], 3, camera_gps.Row(r));
    }
  });
  const Rows track_gps = point_means.Columns(0, 3);
  SegmentMean(camera_gps, points, team, track_gps);
  return track_gps;
}

Workspace::SquareSums Workspace::ViewGeometryRows(const ClusterInput& input, const Rows& camera_gps,
                                                  const Rows& track_gps, const Rows& channels,
                                                  const Rows& row_moments) const {
  const bool with_moments = options.camera_moments;
  SquareSums sums{std::vector<double>(team.size(), 0.0), std::vector<double>(team.size(), 0.0)};
  team.ParallelForChunks(input.NumObservations(), [&](int chunk, size_t begin, size_t end) {
    double sum = 0, toward_sum = 0;
    for (size_t r = begin; r < end; ++r) {
      const float* measurement = &input.measurements[2 * r];
      const float* camera = camera_gps.Row(r);
      const float* track = track_gps.Row(points.index[r]);
      float* to = channels.Row(r);
      for (int a = 0; a < 2; ++a) {
        for (int b = 0; b < 3; ++b) {
          to[3 * a + b] = measurement[a] * (track[b] - camera[b]);
          sum += static_cast<double>(to[3 * a + b]) * to[3 * a + b];
        }
      }
      if (!with_moments) continue;
      float* moment = row_moments.Row(r);
      moment[0] = measurement[0];
      moment[1] = measurement[1];
      for (int b = 0; b < 3; ++b) {
        moment[2 + b] = track[b] - camera[b];
        toward_sum += static_cast<double>(moment[2 + b]) * moment[2 + b];
      }
    }
    sums.channels[chunk] = sum;
    sums.toward[chunk] = toward_sum;
  });
  return sums;
}

Matrix Workspace::CameraMoments(const Rows& row_moments, int64_t num_cameras,
                                float toward_rms) const {
  Matrix moments(num_cameras, 5);
  SegmentMean(row_moments, cameras, team, moments.View());
  for (int64_t j = 0; j < moments.rows; ++j) {
    for (int k = 2; k < 5; ++k) moments.Row(j)[k] /= toward_rms;
  }
  return moments;
}

void Workspace::Residual(const ResidualBlock& block, int64_t in_channels) {
  const int64_t w = options.width;
  const Rows in = x.Columns(0, in_channels);
  const Rows h = y.Columns(0, w);
  ChunkSums sums;
  PermutationEquivariantLayer(in, block.pel1, h, nullptr, &sums);
  const Standardization norm1(Stats(h, sums), /*relu=*/true);
  PermutationEquivariantLayer(h, block.pel2, h, &norm1, &sums);
  const Standardization norm2(Stats(h, sums), /*relu=*/false);
  if (block.has_skip) {
    // The skip's output replaces its input (x holds max channels).
    const Rows skip = x.Columns(0, w);
    ApplyDenseInPlace(in, block.skip, team, skip);
    const Standardization skip_norm(ComputeChannelStats(skip, team), false);
    AddRelu(h, skip, team, &norm2, &skip_norm);
  } else {
    AddRelu(h, in, team, &norm2);
  }
  std::swap(x, y);
}

void Workspace::PermutationEquivariantLayer(const Rows& in, const PeLayer& layer, const Rows& out,
                                            const Standardization* pending, ChunkSums* out_sums) {
  const std::vector<float> global_term = MeanTerms(in, layer, out.cols, pending);
  const Rows point_term = point_means.Columns(0, out.cols);
  const Rows camera_term = camera_means.Columns(0, out.cols);
  ChunkSums* sums = StartChunkSums(out, out_sums);
  ApplyDenseBlocks(in, layer.a, team,
                   [&](int chunk, int64_t begin, int64_t end, const Rows& block) {
                     CombineTerms(block, begin, end, point_term, camera_term, global_term, out,
                                  sums != nullptr ? &(*sums)[chunk * out.cols] : nullptr);
                   });
}

std::vector<float> Workspace::MeanTerms(const Rows& in, const PeLayer& layer, int64_t out_cols,
                                        const Standardization* pending) {
  const Rows point_mean = point_means.Columns(0, in.cols);
  const Rows camera_mean = camera_means.Columns(0, in.cols);
  if (pending != nullptr) {
    StandardizeSegmentMean(in, *pending, points, team, point_mean);
  } else {
    SegmentMean(in, points, team, point_mean);
  }
  SegmentMean(in, cameras, team, camera_mean);
  const std::vector<double> global = GlobalMean(camera_mean);
  ApplyDenseInPlace(point_mean, layer.b, team, point_means.Columns(0, out_cols));
  ApplyDenseInPlace(camera_mean, layer.c, team, camera_means.Columns(0, out_cols));
  std::vector<float> global_row(global.begin(), global.end()), global_term(out_cols);
  ApplyDenseSerial(Rows{global_row.data(), 1, in.cols, in.cols}, layer.d, true,
                   Rows{global_term.data(), 1, out_cols, out_cols});
  return global_term;
}

ChunkSums* Workspace::StartChunkSums(const Rows& out, ChunkSums* out_sums) const {
  if (out_sums == nullptr) return nullptr;
  out_sums->clear();
  const StatsChunks chunks = StatsChunking(out.rows, team);
  if (ParallelForThreads(out.rows, team.size()) != static_cast<size_t>(chunks.count)) {
    return nullptr;
  }
  out_sums->assign(chunks.count * out.cols, 0.0f);
  return out_sums;
}

void Workspace::CombineTerms(const Rows& a, int64_t begin, int64_t end, const Rows& per_point,
                             const Rows& per_camera, const std::vector<float>& global,
                             const Rows& out, float* sums) const {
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

std::vector<double> Workspace::GlobalMean(const Rows& camera_mean) const {
  std::vector<double> mean(camera_mean.cols, 0.0);
  for (size_t m = 0; m < cameras.NumSegments(); ++m) {
    const double count = cameras.offsets[m + 1] - cameras.offsets[m];
    for (int64_t c = 0; c < camera_mean.cols; ++c) mean[c] += count * camera_mean.Row(m)[c];
  }
  const double n = std::max<size_t>(1, cameras.index.size());
  for (double& value : mean) value /= n;
  return mean;
}

ChannelStats Workspace::Stats(const Rows& rows, const ChunkSums& sums) const {
  return ComputeChannelStats(rows, team, sums.empty() ? nullptr : &sums);
}

void Workspace::ContextNormRelu(const Rows& in, const Rows& out) {
  const Rows point_mean = point_means.Columns(0, in.cols);
  const Rows camera_mean = camera_means.Columns(0, in.cols);
  SegmentMean(in, points, team, point_mean);
  SegmentMean(in, cameras, team, camera_mean);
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

}  // namespace native
}  // namespace deepaat
