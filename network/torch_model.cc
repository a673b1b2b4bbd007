#include "network/torch_model.h"

#include <cmath>

namespace deepaat {

torch::Tensor PositionalEncoding(const torch::Tensor& x, int64_t levels) {
  std::vector<torch::Tensor> parts = {x};
  for (int64_t l = 0; l < levels; ++l) {
    const torch::Tensor scaled = x * (std::pow(2.0, static_cast<double>(l)) * M_PI);
    parts.push_back(torch::sin(scaled));
    parts.push_back(torch::cos(scaled));
  }
  return torch::cat(parts, 1);
}

torch::Tensor TowardTrack(const torch::Tensor& gps, const SparseStructure& s) {
  const torch::Tensor camera_gps = s.cameras.Gather(gps);
  return s.points.Gather(s.points.Mean(camera_gps)) - camera_gps;
}

torch::Tensor ViewGeometryFeatures(const torch::Tensor& measurements,
                                   const torch::Tensor& toward_track) {
  const torch::Tensor outer =
      (measurements.unsqueeze(2) * toward_track.unsqueeze(1)).reshape({-1, 6});
  return outer / (outer.square().mean().sqrt() + 1e-12);
}

torch::Tensor CameraMoments(const torch::Tensor& measurements, const torch::Tensor& toward_track,
                            const SparseStructure& s) {
  const torch::Tensor rms = toward_track.square().mean().sqrt() + 1e-12;
  return torch::cat({s.cameras.Mean(measurements), s.cameras.Mean(toward_track) / rms}, 1);
}

torch::Tensor ChannelNorm(const torch::Tensor& x) {
  // batch_norm in training mode without running stats = per-channel
  // standardisation over the nnz rows in one fused op.
  return torch::batch_norm(x, {}, {}, {}, {}, /*training=*/true, /*momentum=*/0.0,
                           /*eps=*/1e-5, /*cudnn_enabled=*/false);
}

PELayerImpl::PELayerImpl(int64_t in, int64_t out) {
  a_ = register_module("a", torch::nn::Linear(in, out));
  b_ = register_module("b", torch::nn::Linear(in, out));
  c_ = register_module("c", torch::nn::Linear(in, out));
  d_ = register_module("d", torch::nn::Linear(in, out));
}

torch::Tensor PELayerImpl::forward(const torch::Tensor& x, const SparseStructure& s) {
  return CombineSegmentTerms(a_(x),
                             b_(s.points.Mean(x)),   // mean over the cameras seeing n
                             c_(s.cameras.Mean(x)),  // mean over the points m sees
                             d_(x.mean(0, /*keepdim=*/true)), 0.25, s);
}

ResidualBlockImpl::ResidualBlockImpl(int64_t in, int64_t out) {
  pel1_ = register_module("pel1", PELayer(in, out));
  pel2_ = register_module("pel2", PELayer(out, out));
  if (in != out) skip_ = register_module("skip", torch::nn::Linear(in, out));
}

torch::Tensor ResidualBlockImpl::forward(const torch::Tensor& x, const SparseStructure& s) {
  torch::Tensor h = ChannelNorm(pel1_(x, s)).relu_();
  h = ChannelNorm(pel2_(h, s));
  if (skip_) {
    h.add_(ChannelNorm(skip_(x)));
  } else {
    h.add_(x);
  }
  return h.relu_();
}

DeepAATModelImpl::DeepAATModelImpl(const ModelOptions& options) : options_(options) {
  const int64_t pe = 1 + 2 * options.pe_levels;
  const int64_t w = options.width;
  const int64_t h = w / 2;
  embed_gps_ = register_module("embed_gps", torch::nn::Linear(3 * pe, options.embed_width));
  embed_des_ = register_module("embed_des", torch::nn::Linear(128, options.embed_width));
  blocks_ = register_module("blocks", torch::nn::ModuleList());
  int64_t in = options.InputChannels();
  for (int64_t i = 0; i < options.depth; ++i) {
    blocks_->push_back(ResidualBlock(in, w));
    in = w;
  }
  head1_ = register_module("head1", torch::nn::Linear(w, h));
  head2_ = register_module("head2", torch::nn::Linear(2 * h, h));
  head3_ = register_module("head3", torch::nn::Linear(2 * h, 1));
  rot1_ = register_module("rot1", torch::nn::Linear(options.RotationInputs(), w));
  rot2_ =
      register_module("rot2", torch::nn::Linear(w, RotationOutputSize(options.rotation_output)));
  pos_gps_ = register_module("pos_gps", torch::nn::Linear(3, h));
  pos1_ = register_module("pos1", torch::nn::Linear(w + h, w));
  pos2_ = register_module("pos2", torch::nn::Linear(w, 3));
  // Start from "position = GPS": a zero offset.
  torch::NoGradGuard no_grad;
  pos2_->weight.mul_(0.01);
  pos2_->bias.zero_();
}

ModelOutput DeepAATModelImpl::forward(const ModelInput& input) {
  const SparseStructure& s = input.structure;
  const int64_t nnz = s.num_observations();
  // Spatial-spectral embedding: Linear([eps(gps), des]) as the sum of its two
  // column blocks, the GPS block evaluated once per camera.
  torch::Tensor embed;
  if (options_.use_descriptors) {
    embed = embed_des_(input.descriptors);
  } else {
    embed = embed_des_->bias.expand({nnz, options_.embed_width}).clone();
  }
  if (options_.use_gps) {
    embed.add_(torch::nn::functional::linear(PositionalEncoding(input.gps, options_.pe_levels),
                                             embed_gps_->weight)
                   .index_select(0, s.cam_idx()));
  }
  std::vector<torch::Tensor> features = {
      embed, PositionalEncoding(input.measurements, options_.pe_levels)};
  // Both the view geometry and the camera moments use it: computed once.
  torch::Tensor toward_track;
  if (options_.use_view_geometry || options_.camera_moments)
    toward_track = TowardTrack(input.gps, s);
  torch::Tensor geometry;
  if (options_.use_view_geometry) {
    geometry = ViewGeometryFeatures(input.measurements, toward_track);
    features.push_back(geometry);
  }
  torch::Tensor x = torch::cat(features, 1);
  for (const auto& block : *blocks_) x = block->as<ResidualBlock>()->forward(x, s);

  ModelOutput output;
  torch::Tensor o = ContextNorm(head1_(x), s).relu_();
  o = ContextNorm(head2_(o), s).relu_();
  output.logits = head3_(o).squeeze(1);

  const torch::Tensor pooled = s.cameras.Mean(x);
  // The rotation head also sees the camera's mean view geometry (and
  // moments) directly.
  std::vector<torch::Tensor> rotation_parts = {pooled};
  if (geometry.defined()) rotation_parts.push_back(s.cameras.Mean(geometry));
  if (options_.camera_moments) {
    rotation_parts.push_back(CameraMoments(input.measurements, toward_track, s));
  }
  const torch::Tensor rotation_in = torch::cat(rotation_parts, 1);
  const torch::Tensor rotation = rot2_(rot1_(rotation_in).relu_());
  if (options_.rotation_output == RotationOutput::kSixD) {
    output.six_d = rotation;
  } else {
    output.quats = torch::nn::functional::normalize(
        rotation, torch::nn::functional::NormalizeFuncOptions().dim(1));
  }
  // Images fix the cluster's shape, not where it sits: a block-wide GPS bias
  // is unobservable, so the offsets are mean-free and only reshape the GPS.
  output.offsets = pos2_(pos1_(torch::cat({pooled, pos_gps_(input.gps)}, 1)).relu_());
  output.offsets = output.offsets - output.offsets.mean(0, /*keepdim=*/true);
  return output;
}

}  // namespace deepaat
