#include "network/sparse.h"

#include <ATen/Parallel.h>

#include <string>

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

// A SegmentIndex's tensors in an autograd context, under `prefix`.
void Save(torch::autograd::AutogradContext* ctx, const SegmentIndex& segments,
          const std::string& prefix = "") {
  ctx->saved_data[prefix + "index"] = segments.index;
  ctx->saved_data[prefix + "order"] = segments.order;
  ctx->saved_data[prefix + "offsets"] = segments.offsets;
  ctx->saved_data[prefix + "count"] = segments.count;
}

torch::Tensor Saved(torch::autograd::AutogradContext* ctx, const std::string& name) {
  return ctx->saved_data[name].toTensor();
}

// Segment sum of `x` by the segments saved under `prefix`.
torch::Tensor SavedSegmentSum(torch::autograd::AutogradContext* ctx, const torch::Tensor& x,
                              const std::string& prefix) {
  return SegmentSum(x, Saved(ctx, prefix + "order"), Saved(ctx, prefix + "offsets"));
}

// Per-row value of the segment mean of `x` by the segments under `prefix`.
torch::Tensor SavedGatheredMean(torch::autograd::AutogradContext* ctx, const torch::Tensor& x,
                                const std::string& prefix) {
  return SavedSegmentSum(ctx, x, prefix)
      .div_(Saved(ctx, prefix + "count"))
      .index_select(0, Saved(ctx, prefix + "index"));
}

struct SegmentMeanFunction : public torch::autograd::Function<SegmentMeanFunction> {
  static torch::Tensor forward(torch::autograd::AutogradContext* ctx, torch::Tensor x,
                               const SegmentIndex& segments) {
    Save(ctx, segments);
    return SegmentSum(x, segments.order, segments.offsets).div_(segments.count);
  }
  static torch::autograd::variable_list backward(torch::autograd::AutogradContext* ctx,
                                                 torch::autograd::variable_list grad) {
    return {(grad[0] / Saved(ctx, "count")).index_select(0, Saved(ctx, "index")), torch::Tensor()};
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
    return {SavedSegmentSum(ctx, grad[0], ""), torch::Tensor()};
  }
};

// fn(i, row i of rows, its point's row of per_point, its camera's row of
// per_camera) for every observation i, in parallel over the rows.
template <typename Fn>
void ForEachObservation(const torch::Tensor& rows, const torch::Tensor& per_point,
                        const torch::Tensor& per_camera, const SparseStructure& s, Fn&& fn) {
  const torch::Tensor x = rows.contiguous(), p = per_point.contiguous(),
                      c = per_camera.contiguous();
  const int64_t d = x.size(1);
  const float* x_data = x.data_ptr<float>();
  const float* p_data = p.data_ptr<float>();
  const float* c_data = c.data_ptr<float>();
  const int64_t* point = s.pt_idx().data_ptr<int64_t>();
  const int64_t* camera = s.cam_idx().data_ptr<int64_t>();
  at::parallel_for(0, x.size(0), 1024, [&](int64_t begin, int64_t end) {
    for (int64_t i = begin; i < end; ++i) {
      fn(i, x_data + i * d, p_data + point[i] * d, c_data + camera[i] * d);
    }
  });
}

struct CombineSegmentTermsFunction : public torch::autograd::Function<CombineSegmentTermsFunction> {
  static torch::Tensor forward(torch::autograd::AutogradContext* ctx, torch::Tensor rows,
                               torch::Tensor per_point, torch::Tensor per_camera,
                               torch::Tensor global, double scale, const SparseStructure& s) {
    ctx->saved_data["scale"] = scale;
    Save(ctx, s.points, "point_");
    Save(ctx, s.cameras, "camera_");
    const torch::Tensor g = global.contiguous();
    const float* g_data = g.data_ptr<float>();
    const int64_t d = rows.size(1);
    torch::Tensor out = torch::empty_like(rows);
    float* out_data = out.data_ptr<float>();
    const float factor = static_cast<float>(scale);
    ForEachObservation(rows, per_point, per_camera, s,
                       [&](int64_t i, const float* row, const float* point, const float* camera) {
                         float* to = out_data + i * d;
                         for (int64_t k = 0; k < d; ++k) {
                           to[k] = (row[k] + point[k] + camera[k] + g_data[k]) * factor;
                         }
                       });
    return out;
  }
  static torch::autograd::variable_list backward(torch::autograd::AutogradContext* ctx,
                                                 torch::autograd::variable_list grad) {
    const torch::Tensor g = grad[0] * ctx->saved_data["scale"].toDouble();
    return {g,
            SavedSegmentSum(ctx, g, "point_"),
            SavedSegmentSum(ctx, g, "camera_"),
            g.sum(0, /*keepdim=*/true),
            torch::Tensor(),
            torch::Tensor()};
  }
};

struct ContextNormFunction : public torch::autograd::Function<ContextNormFunction> {
  static torch::Tensor forward(torch::autograd::AutogradContext* ctx, torch::Tensor rows,
                               const SparseStructure& s) {
    Save(ctx, s.points, "point_");
    Save(ctx, s.cameras, "camera_");
    const torch::Tensor point_mean =
        SegmentSum(rows, s.points.order, s.points.offsets).div_(s.points.count);
    const torch::Tensor camera_mean =
        SegmentSum(rows, s.cameras.order, s.cameras.offsets).div_(s.cameras.count);
    const int64_t d = rows.size(1);
    torch::Tensor out = torch::empty({rows.size(0), 2 * d}, rows.options());
    float* out_data = out.data_ptr<float>();
    ForEachObservation(rows, point_mean, camera_mean, s,
                       [&](int64_t i, const float* row, const float* point, const float* camera) {
                         float* to = out_data + i * 2 * d;
                         for (int64_t k = 0; k < d; ++k) {
                           to[k] = row[k] - point[k];
                           to[d + k] = row[k] - camera[k];
                         }
                       });
    return out;
  }
  static torch::autograd::variable_list backward(torch::autograd::AutogradContext* ctx,
                                                 torch::autograd::variable_list grad) {
    const int64_t d = grad[0].size(1) / 2;
    const torch::Tensor by_point = grad[0].narrow(1, 0, d);
    const torch::Tensor by_camera = grad[0].narrow(1, d, d);
    return {by_point + by_camera - SavedGatheredMean(ctx, by_point, "point_") -
                SavedGatheredMean(ctx, by_camera, "camera_"),
            torch::Tensor()};
  }
};

}  // namespace

torch::Tensor ContextNorm(const torch::Tensor& rows, const SparseStructure& s) {
  return ContextNormFunction::apply(rows, s);
}

torch::Tensor CombineSegmentTerms(const torch::Tensor& rows, const torch::Tensor& per_point,
                                  const torch::Tensor& per_camera, const torch::Tensor& global,
                                  double scale, const SparseStructure& s) {
  return CombineSegmentTermsFunction::apply(rows, per_point, per_camera, global, scale, s);
}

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

SparseStructure::SparseStructure(torch::Tensor cam_idx, torch::Tensor pt_idx, int64_t num_cameras,
                                 int64_t num_points)
    : cameras(std::move(cam_idx), num_cameras), points(std::move(pt_idx), num_points) {}

}  // namespace deepaat
