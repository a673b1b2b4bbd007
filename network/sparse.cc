#include "network/sparse.h"

#include <ATen/Parallel.h>

namespace deepaat {
namespace {

// out[s] = sum of x[order[k]] for k in [offsets[s], offsets[s+1]).
torch::Tensor SegmentSum(const torch::Tensor& x, const torch::Tensor& order_tensor,
                         const torch::Tensor& offsets_tensor) {
  const torch::Tensor input = x.contiguous();
  const int64_t d = input.size(1);
  const int64_t num_segments = offsets_tensor.size(0) - 1;
  torch::Tensor out = torch::zeros({num_segments, d}, input.options());
  const float* src = input.data_ptr<float>();
  float* dst = out.data_ptr<float>();
  const int64_t* order = order_tensor.data_ptr<int64_t>();
  const int64_t* offsets = offsets_tensor.data_ptr<int64_t>();
  at::parallel_for(0, num_segments, 64, [&](int64_t begin, int64_t end) {
    for (int64_t s = begin; s < end; ++s) {
      float* row = dst + s * d;
      for (int64_t k = offsets[s]; k < offsets[s + 1]; ++k) {
        const float* from = src + order[k] * d;
        for (int64_t c = 0; c < d; ++c) row[c] += from[c];
      }
    }
  });
  return out;
}

void Save(torch::autograd::AutogradContext* ctx, const SegmentIndex& segments) {
  ctx->saved_data["index"] = segments.index;
  ctx->saved_data["order"] = segments.order;
  ctx->saved_data["offsets"] = segments.offsets;
  ctx->saved_data["count"] = segments.count;
}

torch::Tensor Saved(torch::autograd::AutogradContext* ctx, const char* name) {
  return ctx->saved_data[name].toTensor();
}

struct SegmentMeanFunction : public torch::autograd::Function<SegmentMeanFunction> {
  static torch::Tensor forward(torch::autograd::AutogradContext* ctx, torch::Tensor x,
                               const SegmentIndex& segments) {
    Save(ctx, segments);
    return SegmentSum(x, segments.order, segments.offsets).div_(segments.count);
  }
  static torch::autograd::variable_list backward(torch::autograd::AutogradContext* ctx,
                                                 torch::autograd::variable_list grad) {
    return {(grad[0] / Saved(ctx, "count")).index_select(0, Saved(ctx, "index")),
            torch::Tensor()};
  }
};

struct SegmentGatherFunction : public torch::autograd::Function<SegmentGatherFunction> {
  static torch::Tensor forward(torch::autograd::AutogradContext* ctx, torch::Tensor y,
                               const SegmentIndex& segments) {
    Save(ctx, segments);
    return y.index_select(0, segments.index);
  }
  static torch::autograd::variable_list backward(torch::autograd::AutogradContext* ctx,
                                                 torch::autograd::variable_list grad) {
    return {SegmentSum(grad[0], Saved(ctx, "order"), Saved(ctx, "offsets")), torch::Tensor()};
  }
};

}  // namespace

SegmentIndex::SegmentIndex(torch::Tensor segment_index, int64_t segments)
    : index(std::move(segment_index)), num_segments(segments) {
  order = std::get<1>(index.sort(/*stable=*/true, /*dim=*/0, /*descending=*/false));
  const torch::Tensor counts = torch::bincount(index, {}, segments);
  offsets = torch::zeros({segments + 1}, torch::kInt64);
  offsets.slice(0, 1).copy_(counts.cumsum(0));
  count = counts.to(torch::kFloat32).clamp_min_(1.0).unsqueeze(1);
}

torch::Tensor SegmentIndex::Mean(const torch::Tensor& x) const {
  return SegmentMeanFunction::apply(x, *this);
}

torch::Tensor SegmentIndex::Gather(const torch::Tensor& y) const {
  return SegmentGatherFunction::apply(y, *this);
}

SparseStructure::SparseStructure(torch::Tensor cam_idx, torch::Tensor pt_idx,
                                 int64_t num_cameras, int64_t num_points)
    : cameras(std::move(cam_idx), num_cameras), points(std::move(pt_idx), num_points) {}

}  // namespace deepaat
