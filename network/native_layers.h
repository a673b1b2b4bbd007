#pragma once
// The layers of the torch-free forward pass (native_network.h) and the
// workspace a pass runs them in: each layer's weights as the kernels of
// native_ops.h take them, and each stage of the model (embedding, view
// geometry, residual blocks, context norm) as an operation on the pass's
// two [nnz x channels] matrices. native_network.cc drives them.
#include <cstdint>
#include <string>
#include <vector>

#include "colmap_ext/util/threading.h"
#include "network/architecture.h"
#include "network/cluster.h"
#include "network/native_network.h"
#include "network/native_ops.h"
#include "network/weights_file.h"

namespace deepaat {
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

struct NativeNetwork::Layers {
  native::Dense embed_gps, embed_des;
  std::vector<native::ResidualBlock> blocks;
  native::Dense head1, head2, head3, rot1, rot2, pos_gps, pos1, pos2;
};

// Every layer of the architecture of a checked weights file.
NativeNetwork::Layers TakeLayers(const WeightsFile& weights);

// The large matrices of a pass, kept between passes (NativeNetwork's pool).
struct NativeNetwork::Buffers {
  native::Buffer x, y;                       // [nnz, max channels]
  native::Buffer point_means, camera_means;  // [N | M, max channels]
};

namespace native {

// Everything one forward pass works in: views of reused buffers, two
// [nnz x channels] matrices (the layers run in place where they can).
struct Workspace {
  const ModelOptions& options;
  const Segments cameras, points;
  ThreadTeam& team;
  Rows x, y;                       // [nnz, max channels]
  Rows point_means, camera_means;  // [N | M, max channels]

  Workspace(const ModelOptions& model, const ClusterInput& input, ThreadTeam& threads,
            NativeNetwork::Buffers& buffers);

  // x[:, 0:E] = des W_des^T + b_des (+ eps(gps) W_gps^T of the row's
  // camera); x[:, E:E+2pe] = eps(measurement).
  void Embed(const ClusterInput& input, const Dense& embed_des, const Dense& embed_gps,
             float descriptor_scale, Matrix& gps);

  // The view-geometry channels into x[:, E+2pe : +6]: K^-1 coordinates
  // times the normalised GPS vector from the row's camera to the mean GPS
  // of its track's cameras, over the RMS of all. Returns their camera means,
  // and with camera_moments the camera means of the K^-1 coordinates and of
  // that vector (over its own RMS) in `moments` ([M, 5]).
  Matrix ViewGeometry(const ClusterInput& input, const Matrix& gps, Matrix* moments);

  // PEL -> Norm -> ReLU -> PEL -> Norm, + skip (identity, or Linear + Norm),
  // -> ReLU; x (in channels) -> x (width channels), y the scratch. Each
  // norm's first sums are taken as its layer writes the rows, and its
  // standardisation is done by the next pass over them (pel2's point means,
  // the final add), bit for bit as standardising in a pass of its own.
  void Residual(const ResidualBlock& block, int64_t in_channels);

  // [rows - mean of its point's rows, rows - mean of its camera's rows],
  // then ReLU: in (d channels) -> out (2d channels).
  void ContextNormRelu(const Rows& in, const Rows& out);

 private:
  // Per chunk of the team's rows (added in chunk order), the sums of
  // squares of the view-geometry channels and of the moments' GPS vectors.
  struct SquareSums {
    std::vector<double> channels, toward;
  };

  // des W^T + b, the uint8 descriptors converted a block of rows at a time.
  void EmbedDescriptors(const ClusterInput& input, const Dense& layer, float scale,
                        const Rows& out) const;
  // Per camera, eps(gps) W_gps^T into camera_means[:, 0:E] (zero without
  // GPS); returns that view.
  Rows EmbedGps(Matrix& gps, const Dense& embed_gps, const std::vector<float>& scales);

  // Each row's camera GPS into camera_gps, their means by point into
  // point_means[:, 0:3]; returns that view.
  Rows TrackGps(const Matrix& gps, const Rows& camera_gps);
  // The view-geometry channels of every row into `channels`, unscaled, and
  // with camera_moments its moment channels into `row_moments`.
  SquareSums ViewGeometryRows(const ClusterInput& input, const Rows& camera_gps,
                              const Rows& track_gps, const Rows& channels,
                              const Rows& row_moments) const;
  // The camera means of `row_moments`, the GPS vector over `toward_rms`.
  Matrix CameraMoments(const Rows& row_moments, int64_t num_cameras, float toward_rms) const;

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
                                   const Standardization* pending, ChunkSums* out_sums);
  // The B, C and D terms of `layer` on in's means (taken before the maps:
  // exact, since they are affine): per point in point_means[:, 0:out_cols],
  // per camera in camera_means[:, 0:out_cols], each replacing its means;
  // returns the global one. `pending` as PermutationEquivariantLayer's.
  std::vector<float> MeanTerms(const Rows& in, const PeLayer& layer, int64_t out_cols,
                               const Standardization* pending);
  // `out_sums` (may be null) cleared; sized and returned when the team's
  // chunks of out's rows are the norm's (StatsChunking), else null.
  ChunkSums* StartChunkSums(const Rows& out, ChunkSums* out_sums) const;
  // Observation-wise: out[i] = (a[i] + per_point[point of i] +
  // per_camera[camera of i] + global) / 4 for rows i in [begin, end), a
  // holding those rows' A x.
  // `sums` (may be null): the output rows' column sums are added to it.
  void CombineTerms(const Rows& a, int64_t begin, int64_t end, const Rows& per_point,
                    const Rows& per_camera, const std::vector<float>& global, const Rows& out,
                    float* sums) const;
  // The mean of all rows, from the camera means (every row has one camera).
  std::vector<double> GlobalMean(const Rows& camera_mean) const;
  // The norm of rows whose first sums may have been taken (`sums` not empty).
  ChannelStats Stats(const Rows& rows, const ChunkSums& sums) const;
};

}  // namespace native
}  // namespace deepaat
