#pragma once
// Sparse M x N x D observation tensors: values [nnz, D] with int64 cam_idx /
// pt_idx per row. Means over a camera's or a point's observations are
// segment sums over a CSR ordering (one pass, parallel over segments, no
// atomics), with autograd-aware gathers back to the rows. No dense M x N
// tensor is ever built.
#include <torch/torch.h>

namespace deepaat {

// Rows grouped by segment: rows order[offsets[s] .. offsets[s+1]) belong to
// segment s.
struct SegmentIndex {
  torch::Tensor index;    // int64 [nnz]: segment of each row
  torch::Tensor order;    // int64 [nnz]: rows sorted by segment (stable)
  torch::Tensor offsets;  // int64 [S + 1]
  torch::Tensor count;    // float [S, 1], clamped to >= 1
  int64_t num_segments = 0;

  SegmentIndex() = default;
  SegmentIndex(torch::Tensor index, int64_t num_segments);
  // [nnz, d] -> [S, d] mean over each segment's rows (differentiable).
  torch::Tensor Mean(const torch::Tensor& x) const;
  // [S, d] -> [nnz, d]: row i gets segment index[i]'s value (differentiable).
  torch::Tensor Gather(const torch::Tensor& y) const;
};

// Observation structure of one cluster.
struct SparseStructure {
  SegmentIndex cameras;  // segments = cameras (rows of the M x N matrix)
  SegmentIndex points;   // segments = points (columns)

  SparseStructure() = default;
  SparseStructure(torch::Tensor cam_idx, torch::Tensor pt_idx, int64_t num_cameras,
                  int64_t num_points);
  int64_t num_observations() const { return cameras.index.size(0); }
  int64_t num_cameras() const { return cameras.num_segments; }
  int64_t num_points() const { return points.num_segments; }
  const torch::Tensor& cam_idx() const { return cameras.index; }
  const torch::Tensor& pt_idx() const { return points.index; }
};

// [rows - mean of the rows of its point, rows - mean of the rows of its
// camera]: [nnz, 2d] from [nnz, d], the outlier head's context
// normalisation, in one pass over the rows after the two means.
// Differentiable.
torch::Tensor ContextNorm(const torch::Tensor& rows, const SparseStructure& s);

// (rows + per_point[point of row] + per_camera[camera of row] + global) *
// scale: [nnz, d] from [nnz, d], [N, d], [M, d], [1, d]. The combination of
// a PE layer's four terms in one pass over the rows (the gathers, adds and
// scale as separate ops made six passes over [nnz, d]). Differentiable.
torch::Tensor CombineSegmentTerms(const torch::Tensor& rows, const torch::Tensor& per_point,
                                  const torch::Tensor& per_camera, const torch::Tensor& global,
                                  double scale, const SparseStructure& s);

}  // namespace deepaat
