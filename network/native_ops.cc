#include "network/native_ops.h"

#include <cblas.h>

#include <algorithm>
#include <cmath>

#include "colmap_ext/error.h"
#include "mapper/sfm/parallel.h"

namespace deepaat::native {
namespace {

// Rows per sgemm call: a block of x and of out stays in the L2 cache while
// the epilogue runs over it.
constexpr int64_t kRowBlock = 256;

}  // namespace

Dense TakeDense(const WeightsFile& weights, const std::string& name) {
  const WeightsTensor& weight = weights.Tensor(name + ".weight");
  const WeightsTensor& bias = weights.Tensor(name + ".bias");
  Dense layer;
  layer.out = weight.shape.at(0);
  layer.in = weight.shape.at(1);
  layer.weight = weight.values;
  layer.bias = bias.values;
  return layer;
}

Segments::Segments(std::vector<uint32_t> row_segment, size_t num_segments)
    : index(std::move(row_segment)), order(index.size()), offsets(num_segments + 1, 0) {
  for (const uint32_t s : index) {
    if (s >= num_segments) throw Error("network input: segment index out of range");
    ++offsets[s + 1];
  }
  for (size_t s = 0; s < num_segments; ++s) offsets[s + 1] += offsets[s];
  std::vector<uint32_t> next(offsets.begin(), offsets.end() - 1);
  for (size_t row = 0; row < index.size(); ++row) order[next[index[row]]++] = row;
}

void SegmentMean(const Rows& x, const Segments& segments, ThreadTeam& team, const Rows& out) {
  const int64_t d = x.cols;
  team.ParallelFor(segments.NumSegments(), [&](size_t begin, size_t end) {
    for (size_t s = begin; s < end; ++s) {
      float* to = out.Row(s);
      std::fill(to, to + d, 0.0f);
      const uint32_t first = segments.offsets[s], last = segments.offsets[s + 1];
      for (uint32_t k = first; k < last; ++k) {
        const float* from = x.Row(segments.order[k]);
        for (int64_t c = 0; c < d; ++c) to[c] += from[c];
      }
      if (last > first) {
        const float count = static_cast<float>(last - first);
        for (int64_t c = 0; c < d; ++c) to[c] /= count;
      }
    }
  });
}

namespace {

void CheckShapes(const Rows& x, const Dense& layer, const Rows& out) {
  if (x.cols != layer.in || out.cols != layer.out || x.rows != out.rows) {
    throw Error("network: layer of " + std::to_string(layer.in) + " -> " +
                std::to_string(layer.out) + " applied to " + std::to_string(x.cols) + " -> " +
                std::to_string(out.cols) + " columns");
  }
}

// Rows [first, first + rows) of out = x W^T (+ b).
void DenseRows(const Rows& x, const Dense& layer, bool add_bias, int64_t first, int64_t rows,
               const Rows& out) {
  if (add_bias) {
    for (int64_t r = first; r < first + rows; ++r) {
      std::copy(layer.bias.begin(), layer.bias.end(), out.Row(r));
    }
  }
  cblas_sgemm(CblasRowMajor, CblasNoTrans, CblasTrans, rows, layer.out, layer.in, 1.0f,
              x.Row(first), x.stride, layer.weight.data(), layer.in, add_bias ? 1.0f : 0.0f,
              out.Row(first), out.stride);
}

}  // namespace

void ApplyDense(const Rows& x, const Dense& layer, ThreadTeam& team, const Rows& out) {
  CheckShapes(x, layer, out);
  team.ParallelFor(x.rows, [&](size_t begin, size_t end) {
    ApplyDenseSerial(x.RowRange(begin, end - begin), layer, true, out.RowRange(begin, end - begin));
  });
}

void ApplyDenseSerial(const Rows& x, const Dense& layer, bool add_bias, const Rows& out) {
  CheckShapes(x, layer, out);
  for (int64_t first = 0; first < x.rows; first += kRowBlock) {
    DenseRows(x, layer, add_bias, first, std::min<int64_t>(kRowBlock, x.rows - first), out);
  }
}

Rows Buffer::Shape(int64_t rows, int64_t cols) {
  if (rows * cols > capacity_) {
    values_.reset();  // the old storage goes before the new one is touched
    values_.reset(new float[rows * cols]);
    capacity_ = rows * cols;
  }
  return {values_.get(), rows, cols, cols};
}

void ApplyDenseBlocks(const Rows& x, const Dense& layer, ThreadTeam& team,
                      const RowBlockConsumer& consume) {
  team.ParallelFor(x.rows, [&](size_t begin, size_t end) {
    std::vector<float> scratch(std::min<int64_t>(kRowBlock, end - begin) * layer.out);
    for (int64_t first = begin; first < static_cast<int64_t>(end); first += kRowBlock) {
      const int64_t rows = std::min<int64_t>(kRowBlock, end - first);
      const Rows block{scratch.data(), rows, layer.out, layer.out};
      ApplyDenseSerial(x.RowRange(first, rows), layer, true, block);
      consume(first, first + rows, block);
    }
  });
}

void ApplyDenseInPlace(const Rows& x, const Dense& layer, ThreadTeam& team, const Rows& out) {
  ApplyDenseBlocks(x, layer, team, [&](int64_t first, int64_t end, const Rows& block) {
    for (int64_t r = first; r < end; ++r) {
      std::copy_n(block.Row(r - first), block.cols, out.Row(r));
    }
  });
}

ChannelStats ComputeChannelStats(const Rows& x, ThreadTeam& team) {
  // libtorch 1.13's batch_norm (training mode, [N, C] input) reduces in
  // this order: the rows in num_chunks contiguous chunks of ceil(N /
  // num_chunks), float sums per chunk (of x, then of (x - mean)^2), the
  // chunk sums added in double. Its float rounding of a mean, magnified by
  // 1/std where a channel's mean is large against its spread, moved the
  // shipped network's logits by 1e-4; double sums here did not remove that.
  const int64_t n = x.rows, d = x.cols;
  const int64_t chunks = std::max<int64_t>(1, std::min<int64_t>(team.size(), n));
  const int64_t chunk_rows = (n + chunks - 1) / std::max<int64_t>(1, chunks);
  std::vector<float> partial(chunks * d);
  auto reduce = [&](auto&& accumulate) {
    std::fill(partial.begin(), partial.end(), 0.0f);
    team.Run(static_cast<int>(chunks), [&](int chunk) {
      float* sums = &partial[chunk * d];
      const int64_t end = std::min(n, (static_cast<int64_t>(chunk) + 1) * chunk_rows);
      for (int64_t r = chunk * chunk_rows; r < end; ++r) accumulate(x.Row(r), sums);
    });
    std::vector<double> total(d, 0.0);
    for (int64_t chunk = 0; chunk < chunks; ++chunk) {
      for (int64_t c = 0; c < d; ++c) total[c] += partial[chunk * d + c];
    }
    return total;
  };
  ChannelStats stats;
  stats.mean.resize(d);
  stats.inv_std.resize(d);
  const std::vector<double> sums = reduce([d](const float* row, float* sums) {
    for (int64_t c = 0; c < d; ++c) sums[c] += row[c];
  });
  for (int64_t c = 0; c < d; ++c) stats.mean[c] = static_cast<float>(sums[c] / std::max<int64_t>(1, n));
  const float* mean = stats.mean.data();
  const std::vector<double> squares = reduce([d, mean](const float* row, float* sums) {
    for (int64_t c = 0; c < d; ++c) {
      const float deviation = row[c] - mean[c];
      sums[c] += deviation * deviation;
    }
  });
  for (int64_t c = 0; c < d; ++c) {
    const float variance = static_cast<float>(squares[c]) / static_cast<float>(std::max<int64_t>(1, n));
    stats.inv_std[c] = static_cast<float>(1.0 / std::sqrt(static_cast<double>(variance) + 1e-5));
  }
  return stats;
}

void Standardize(const Rows& x, const ChannelStats& stats, bool relu, ThreadTeam& team) {
  // libtorch's x * alpha + beta, alpha = 1 / std, beta = -mean / std.
  const int64_t d = x.cols;
  std::vector<float> beta(d);
  for (int64_t c = 0; c < d; ++c) beta[c] = -(stats.mean[c] * stats.inv_std[c]);
  const float* alpha = stats.inv_std.data();
  team.ParallelFor(x.rows, [&](size_t begin, size_t end) {
    for (size_t r = begin; r < end; ++r) {
      float* row = x.Row(r);
      for (int64_t c = 0; c < d; ++c) {
        const float value = row[c] * alpha[c] + beta[c];
        row[c] = relu ? std::max(value, 0.0f) : value;
      }
    }
  });
}

void Relu(const Rows& x) {
  for (int64_t r = 0; r < x.rows; ++r) {
    float* row = x.Row(r);
    for (int64_t c = 0; c < x.cols; ++c) row[c] = std::max(row[c], 0.0f);
  }
}

void AddRelu(const Rows& x, const Rows& y, ThreadTeam& team) {
  team.ParallelFor(x.rows, [&](size_t begin, size_t end) {
    for (size_t r = begin; r < end; ++r) {
      float* to = x.Row(r);
      const float* from = y.Row(r);
      for (int64_t c = 0; c < x.cols; ++c) to[c] = std::max(to[c] + from[c], 0.0f);
    }
  });
}

}  // namespace deepaat::native
