#pragma once
// The kernels of the torch-free forward pass (native_network.h): row-major
// float matrices over a cluster's observations, segment means by camera or
// point, linear maps on OpenBLAS sgemm, per-channel normalisation. Every
// kernel runs on a ThreadTeam over rows or segments and allocates nothing
// per row.
#include <algorithm>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "colmap_ext/util/threading.h"
#include "network/weights_file.h"

namespace deepaat::native {

// A row-major view: rows x cols values, row r at data + r * stride.
struct Rows {
  float* data = nullptr;
  int64_t rows = 0;
  int64_t cols = 0;
  int64_t stride = 0;

  float* Row(int64_t r) const { return data + r * stride; }
  // Columns [begin, begin + count) of every row.
  Rows Columns(int64_t begin, int64_t count) const { return {data + begin, rows, count, stride}; }
  // Rows [begin, begin + count).
  Rows RowRange(int64_t begin, int64_t count) const { return {Row(begin), count, cols, stride}; }
};

// Owns rows x cols values (stride = cols).
struct Matrix {
  std::vector<float> values;
  int64_t rows = 0, cols = 0;

  Matrix() = default;
  Matrix(int64_t r, int64_t c) : values(r * c, 0.0f), rows(r), cols(c) {}
  Rows View() { return {values.data(), rows, cols, cols}; }
  float* Row(int64_t r) { return values.data() + r * cols; }
  Rows Columns(int64_t begin, int64_t count) { return View().Columns(begin, count); }
};

// Storage for a reused matrix: not zero-filled (every op writes what the
// next one reads), grown but never shrunk, so a reused workspace is sized
// once for the largest cluster it has seen.
class Buffer {
 public:
  // A rows x cols view (stride cols) of the storage, grown if needed.
  Rows Shape(int64_t rows, int64_t cols);

 private:
  std::unique_ptr<float[]> values_;
  int64_t capacity_ = 0;
};

// Linear(in, out) of libtorch: y = x W^T + b, W [out, in] row-major.
struct Dense {
  int64_t in = 0, out = 0;
  std::vector<float> weight;
  std::vector<float> bias;
};

// The layer `name` (name.weight, name.bias) of a checked weights file.
Dense TakeDense(const WeightsFile& weights, const std::string& name);

// Observations grouped by segment (camera or point): rows order[offsets[s]
// .. offsets[s + 1]) belong to segment s, in increasing row order.
struct Segments {
  std::vector<uint32_t> index;    // [nnz] segment of each row
  std::vector<uint32_t> order;    // [nnz]
  std::vector<uint32_t> offsets;  // [S + 1]

  Segments() = default;
  Segments(std::vector<uint32_t> row_segment, size_t num_segments);
  size_t NumSegments() const { return offsets.size() - 1; }
};

// out[s] = mean of the rows of segment s (0 for an empty one); out has
// x.cols columns and NumSegments() rows.
void SegmentMean(const Rows& x, const Segments& segments, ThreadTeam& team, const Rows& out);

// out = x W^T + b in row blocks on the team.
void ApplyDense(const Rows& x, const Dense& layer, ThreadTeam& team, const Rows& out);
// The same on the calling thread alone (a few rows, or inside a task).
void ApplyDenseSerial(const Rows& x, const Dense& layer, bool add_bias, const Rows& out);

// consume(chunk, first_row, end_row, block) with block = x W^T + b of those
// rows, in row blocks on the team; chunk is the team's chunk (ThreadTeam::
// ParallelForChunks) the rows belong to, each chunk's blocks in row order.
// The block is scratch, so consume may write the rows of x it came from (an
// in-place layer).
using RowBlockConsumer = std::function<void(int, int64_t, int64_t, const Rows&)>;
void ApplyDenseBlocks(const Rows& x, const Dense& layer, ThreadTeam& team,
                      const RowBlockConsumer& consume);
// out = x W^T + b where out may be x itself (out.cols <= x.stride).
void ApplyDenseInPlace(const Rows& x, const Dense& layer, ThreadTeam& team, const Rows& out);

// Per-column mean and 1 / sqrt(biased variance + eps) over all rows
// (libtorch's batch_norm in training mode, without affine), reduced in
// libtorch's order over one chunk of rows per thread of the team (libtorch
// chunks by its thread count).
struct ChannelStats {
  std::vector<float> mean, inv_std;
};
// The chunks of rows the statistics are reduced over.
struct StatsChunks {
  int64_t count = 1, rows = 0;  // chunks, rows per chunk (the last may have fewer)
};
StatsChunks StatsChunking(int64_t num_rows, const ThreadTeam& team);
// Per chunk of StatsChunking, the float sums of each column over its rows
// in row order ([count x cols]): the first of the two reductions, which a
// kernel writing the rows can take on the way (exactly the same sums).
using ChunkSums = std::vector<float>;
// `first_sums` (may be null): those sums, already taken.
ChannelStats ComputeChannelStats(const Rows& x, ThreadTeam& team,
                                 const ChunkSums* first_sums = nullptr);

// libtorch's standardisation, x * alpha + beta with alpha = inv_std and
// beta = -mean * inv_std, then max(x, 0) if relu. One rule for every
// kernel that standardises rows (the norms have no pass of their own: the
// next pass over the rows applies them).
struct Standardization {
  std::vector<float> alpha, beta;
  bool relu = false;

  Standardization(const ChannelStats& stats, bool relu);
  void Apply(float* row) const {
    const int64_t d = static_cast<int64_t>(alpha.size());
    for (int64_t c = 0; c < d; ++c) {
      const float value = row[c] * alpha[c] + beta[c];
      row[c] = relu ? std::max(value, 0.0f) : value;
    }
  }
};
// Standardises x in place and takes SegmentMean of the standardised rows,
// in one pass over x: every row must belong to exactly one segment (a point's or a
// camera's rows).
void StandardizeSegmentMean(const Rows& x, const Standardization& norm, const Segments& segments,
                            ThreadTeam& team, const Rows& out);

// x = max(x, 0) on the calling thread (a few rows).
void Relu(const Rows& x);
// x = max(x + y, 0) elementwise (a residual block's end), x and y first
// standardised by x_norm / y_norm where given (y stays unchanged).
void AddRelu(const Rows& x, const Rows& y, ThreadTeam& team,
             const Standardization* x_norm = nullptr, const Standardization* y_norm = nullptr);

}  // namespace deepaat::native
