#pragma once
// The DeepAAT model in libtorch (docs/network.md, "Model"; the DeepAAT
// paper, Chen et al.): positional encoding, spatial-spectral embedding,
// residual permutation-equivariant encoder over sparse observation
// tensors, outlier head with context norm, pose decoder.
// Sparse tensors are values [nnz, D] + int64 cam_idx / pt_idx; every mean
// over a row or column is index_add_ then a divide by the count.
#include <torch/torch.h>

#include <string>

#include "network/architecture.h"
#include "network/sparse.h"

namespace deepaat {

struct ModelInput {
  SparseStructure structure;
  torch::Tensor measurements;  // float [nnz, 2]
  torch::Tensor descriptors;   // float [nnz, 128], already scaled (/128)
  torch::Tensor gps;           // float [M, 3], normalised
};

struct ModelOutput {
  torch::Tensor logits;  // [nnz]
  // World->camera rotation, as the architecture's rotation_output says:
  torch::Tensor quats;    // [M, 4] unit (w, x, y, z), sign not fixed (quaternion)
  torch::Tensor six_d;    // [M, 6] raw two columns, Gram-Schmidt gives R (6d)
  torch::Tensor offsets;  // [M, 3] normalised centre = gps + offset; mean-free
};

// Per observation, the normalised GPS vector from its camera to the mean
// GPS of the cameras that see its track: [nnz, 3] (`gps` [M, 3]).
torch::Tensor TowardTrack(const torch::Tensor& gps, const SparseStructure& s);

// Per observation, the outer product of its K^-1 coordinates (2) with its
// TowardTrack vector (3), divided by the cluster's RMS: [nnz, 6]. A camera's
// mean of it regresses image offsets on ground offsets, i.e. it holds the
// camera's heading and tilt, which a small ReLU net can hardly form from the
// two inputs by itself.
torch::Tensor ViewGeometryFeatures(const torch::Tensor& measurements,
                                   const torch::Tensor& toward_track);

// Per camera, its observations' mean K^-1 coordinates (2) and mean
// TowardTrack vector (over that vector's RMS in the cluster; 3): [M, 5], for
// the rotation head (ModelOptions::camera_moments).
torch::Tensor CameraMoments(const torch::Tensor& measurements, const torch::Tensor& toward_track,
                            const SparseStructure& s);

// eps(x) = [x, sin(2^l pi x), cos(2^l pi x)]_{l<L} per column: [n, c(1+2L)].
torch::Tensor PositionalEncoding(const torch::Tensor& x, int64_t levels);

// Per-channel normalisation over all observations (no learned affine).
torch::Tensor ChannelNorm(const torch::Tensor& x);

// y = (A x + B mean_cams(x) + C mean_points(x) + D mean_all(x)) / 4.
// The means are taken before the linear maps (exact, since they are affine),
// so B, C, D run on N, M and 1 rows instead of nnz.
class PELayerImpl : public torch::nn::Module {
 public:
  PELayerImpl(int64_t in, int64_t out);
  torch::Tensor forward(const torch::Tensor& x, const SparseStructure& s);

 private:
  torch::nn::Linear a_{nullptr}, b_{nullptr}, c_{nullptr}, d_{nullptr};
};
TORCH_MODULE(PELayer);

// PEL -> Norm -> ReLU -> PEL -> Norm, + skip (identity, or Linear + Norm).
class ResidualBlockImpl : public torch::nn::Module {
 public:
  ResidualBlockImpl(int64_t in, int64_t out);
  torch::Tensor forward(const torch::Tensor& x, const SparseStructure& s);

 private:
  PELayer pel1_{nullptr}, pel2_{nullptr};
  torch::nn::Linear skip_{nullptr};
};
TORCH_MODULE(ResidualBlock);

class DeepAATModelImpl : public torch::nn::Module {
 public:
  explicit DeepAATModelImpl(const ModelOptions& options);
  ModelOutput forward(const ModelInput& input);
  const ModelOptions& options() const { return options_; }

 private:
  ModelOptions options_;
  torch::nn::Linear embed_gps_{nullptr}, embed_des_{nullptr};
  torch::nn::ModuleList blocks_;
  torch::nn::Linear head1_{nullptr}, head2_{nullptr}, head3_{nullptr};
  torch::nn::Linear rot1_{nullptr}, rot2_{nullptr};
  torch::nn::Linear pos_gps_{nullptr}, pos1_{nullptr}, pos2_{nullptr};
};
TORCH_MODULE(DeepAATModel);

}  // namespace deepaat
