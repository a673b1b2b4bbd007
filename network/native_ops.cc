#include "network/native_ops.h"

#include <cblas.h>

#include <algorithm>
#include <cmath>

#include "colmap_ext/util/error.h"
#include "colmap_ext/util/threading.h"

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

namespace {

// SegmentMean with prepare(row) run on each row (in place) before it is
// summed; every row is visited once if every row is in one segment.
template <typename Prepare>
void SegmentMeanOf(const Rows& x, const Segments& segments, ThreadTeam& team, const Rows& out,
                   const Prepare& prepare) {
  const int64_t d = x.cols;
  team.ParallelFor(segments.NumSegments(), [&](size_t begin, size_t end) {
    for (size_t s = begin; s < end; ++s) {
      float* to = out.Row(s);
      std::fill(to, to + d, 0.0f);
      const uint32_t first = segments.offsets[s], last = segments.offsets[s + 1];
      for (uint32_t k = first; k < last; ++k) {
        float* from = x.Row(segments.order[k]);
        prepare(from);
        for (int64_t c = 0; c < d; ++c) to[c] += from[c];
      }
      if (last > first) {
        const float count = static_cast<float>(last - first);
        for (int64_t c = 0; c < d; ++c) to[c] /= count;
      }
    }
  });
}

}  // namespace

void SegmentMean(const Rows& x, const Segments& segments, ThreadTeam& team, const Rows& out) {
  SegmentMeanOf(x, segments, team, out, [](float*) {});
}

void StandardizeSegmentMean(const Rows& x, const Standardization& norm, const Segments& segments,
                            ThreadTeam& team, const Rows& out) {
  if (segments.index.size() != static_cast<size_t>(x.rows)) {
    throw Error("network: a fused standardisation needs one segment per row");
  }
  SegmentMeanOf(x, segments, team, out, [&norm](float* row) { norm.Apply(row); });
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
  team.ParallelForChunks(x.rows, [&](int chunk, size_t begin, size_t end) {
    std::vector<float> scratch(std::min<int64_t>(kRowBlock, end - begin) * layer.out);
    for (int64_t first = begin; first < static_cast<int64_t>(end); first += kRowBlock) {
      const int64_t rows = std::min<int64_t>(kRowBlock, end - first);
      const Rows block{scratch.data(), rows, layer.out, layer.out};
      ApplyDenseSerial(x.RowRange(first, rows), layer, true, block);
      consume(chunk, first, first + rows, block);
    }
  });
}

void ApplyDenseInPlace(const Rows& x, const Dense& layer, ThreadTeam& team, const Rows& out) {
  ApplyDenseBlocks(x, layer, team, [&](int, int64_t first, int64_t end, const Rows& block) {
    for (int64_t r = first; r < end; ++r) {
      std::copy_n(block.Row(r - first), block.cols, out.Row(r));
    }
  });
}

StatsChunks StatsChunking(int64_t num_rows, const ThreadTeam& team) {
  StatsChunks chunks;
  chunks.count = std::max<int64_t>(1, std::min<int64_t>(team.size(), num_rows));
  chunks.rows = (num_rows + chunks.count - 1) / chunks.count;
  return chunks;
}

ChannelStats ComputeChannelStats(const Rows& x, ThreadTeam& team, const ChunkSums* first_sums) {
  // libtorch 1.13's batch_norm (training mode, [N, C] input) reduces in
  // this order: the rows in num_chunks contiguous chunks of ceil(N /
  // num_chunks), float sums per chunk (of x, then of (x - mean)^2), the
  // chunk sums added in double. Its float rounding of a mean, magnified by
  // 1/std where a channel's mean is large against its spread, moved the
  // shipped network's logits by 1e-4; double sums here did not remove that.
  const int64_t n = x.rows, d = x.cols;
  const StatsChunks chunks = StatsChunking(n, team);
  if (first_sums != nullptr && first_sums->size() != static_cast<size_t>(chunks.count * d)) {
    throw Error("network: channel sums of another chunking");
  }
  auto reduce = [&](auto&& accumulate) {
    ChunkSums partial(chunks.count * d, 0.0f);
    team.Run(static_cast<int>(chunks.count), [&](int chunk) {
      float* sums = &partial[chunk * d];
      const int64_t end = std::min(n, (static_cast<int64_t>(chunk) + 1) * chunks.rows);
      for (int64_t r = chunk * chunks.rows; r < end; ++r) accumulate(x.Row(r), sums);
    });
    return partial;
  };
  auto total = [&](const ChunkSums& partial) {
    std::vector<double> sum(d, 0.0);
    for (int64_t chunk = 0; chunk < chunks.count; ++chunk) {
      for (int64_t c = 0; c < d; ++c) sum[c] += partial[chunk * d + c];
    }
    return sum;
  };
  ChannelStats stats;
  stats.mean.resize(d);
  stats.inv_std.resize(d);
  const std::vector<double> sums =
      total(first_sums != nullptr ? *first_sums : reduce([d](const float* row, float* sums) {
        for (int64_t c = 0; c < d; ++c) sums[c] += row[c];
      }));
  for (int64_t c = 0; c < d; ++c)
    stats.mean[c] = static_cast<float>(sums[c] / std::max<int64_t>(1, n));
  const float* mean = stats.mean.data();
  const std::vector<double> squares = total(reduce([d, mean](const float* row, float* sums) {
    for (int64_t c = 0; c < d; ++c) {
      const float deviation = row[c] - mean[c];
      sums[c] += deviation * deviation;
    }
  }));
  for (int64_t c = 0; c < d; ++c) {
    const float variance =
        static_cast<float>(squares[c]) / static_cast<float>(std::max<int64_t>(1, n));
    stats.inv_std[c] = static_cast<float>(1.0 / std::sqrt(static_cast<double>(variance) + 1e-5));
  }
  return stats;
}

Standardization::Standardization(const ChannelStats& stats, bool relu_after)
    : alpha(stats.inv_std), beta(stats.mean.size()), relu(relu_after) {
  for (size_t c = 0; c < beta.size(); ++c) beta[c] = -(stats.mean[c] * stats.inv_std[c]);
}

void Relu(const Rows& x) {
  for (int64_t r = 0; r < x.rows; ++r) {
    float* row = x.Row(r);
    for (int64_t c = 0; c < x.cols; ++c) row[c] = std::max(row[c], 0.0f);
  }
}

void AddRelu(const Rows& x, const Rows& y, ThreadTeam& team, const Standardization* x_norm,
             const Standardization* y_norm) {
  team.ParallelFor(x.rows, [&](size_t begin, size_t end) {
    std::vector<float> standardized(y_norm != nullptr ? y.cols : 0);
    for (size_t r = begin; r < end; ++r) {
      float* to = x.Row(r);
      const float* from = y.Row(r);
      if (x_norm != nullptr) x_norm->Apply(to);
      if (y_norm != nullptr) {
        std::copy_n(from, y.cols, standardized.data());
        y_norm->Apply(standardized.data());
        from = standardized.data();
      }
      for (int64_t c = 0; c < x.cols; ++c) to[c] = std::max(to[c] + from[c], 0.0f);
    }
  });
}

}  // namespace deepaat::native
