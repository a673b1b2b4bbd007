// Normalized-cut clustering of the image graph.
#include "mapper/sfm/clustering.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>
#include <random>
#include <set>

#include "colmap_ext/util/error.h"
#include "mapper/sfm/image_graph.h"

namespace deepaat {
namespace {

ImagePair Pair(uint32_t a, uint32_t b, uint32_t w) { return ImagePair{a, b, w}; }

// Two dense blobs [0, n) and [n, 2n) with strong edges inside, and a few
// weak edges between them.
std::vector<ImagePair> TwoBlobs(uint32_t n, uint32_t strong, uint32_t weak) {
  std::vector<ImagePair> pairs;
  for (uint32_t blob = 0; blob < 2; ++blob) {
    for (uint32_t i = 0; i < n; ++i) {
      for (uint32_t j = i + 1; j < n; ++j)
        pairs.push_back(Pair(blob * n + i, blob * n + j, strong));
    }
  }
  for (uint32_t k = 0; k < 5; ++k) pairs.push_back(Pair(k, n + (k * 7) % n, weak));
  return pairs;
}

// A serpentine survey grid: rows x cols images, neighbours along and across
// strips (and diagonals) matched, weights falling with distance.
std::vector<ImagePair> SurveyGrid(uint32_t rows, uint32_t cols, std::mt19937* rng) {
  std::uniform_int_distribution<uint32_t> jitter(0, 40);
  std::vector<ImagePair> pairs;
  auto id = [cols](uint32_t r, uint32_t c) { return r * cols + c; };
  for (uint32_t r = 0; r < rows; ++r) {
    for (uint32_t c = 0; c < cols; ++c) {
      if (c + 1 < cols) pairs.push_back(Pair(id(r, c), id(r, c + 1), 300 + jitter(*rng)));
      if (c + 2 < cols) pairs.push_back(Pair(id(r, c), id(r, c + 2), 120 + jitter(*rng)));
      if (r + 1 < rows) pairs.push_back(Pair(id(r, c), id(r + 1, c), 200 + jitter(*rng)));
      if (r + 1 < rows && c + 1 < cols) {
        pairs.push_back(Pair(id(r, c), id(r + 1, c + 1), 80 + jitter(*rng)));
        pairs.push_back(Pair(id(r, c + 1), id(r + 1, c), 80 + jitter(*rng)));
      }
    }
  }
  return pairs;
}

void ExpectPartition(const std::vector<std::vector<uint32_t>>& clusters, size_t num_vertices) {
  std::vector<int> count(num_vertices, 0);
  for (const auto& cluster : clusters) {
    EXPECT_FALSE(cluster.empty());
    EXPECT_TRUE(std::is_sorted(cluster.begin(), cluster.end()));
    for (uint32_t v : cluster) {
      ASSERT_LT(v, num_vertices);
      ++count[v];
    }
  }
  for (size_t v = 0; v < num_vertices; ++v) EXPECT_EQ(count[v], 1) << "vertex " << v;
}

TEST(ImageGraph, BuildsSymmetricCsrAndMergesDuplicates) {
  const ImageGraph graph(4, {Pair(0, 1, 10), Pair(1, 0, 5), Pair(2, 3, 7), Pair(1, 1, 9)});
  EXPECT_EQ(graph.NumVertices(), 4u);
  EXPECT_EQ(graph.NumEdges(), 2u);
  EXPECT_DOUBLE_EQ(graph.Degree(0), 15.0);
  EXPECT_DOUBLE_EQ(graph.Degree(1), 15.0);  // self pair ignored
  EXPECT_DOUBLE_EQ(graph.Degree(3), 7.0);
  const auto components = ConnectedComponents(graph);
  ASSERT_EQ(components.size(), 2u);
  EXPECT_EQ(components[0], (std::vector<uint32_t>{0, 1}));
  EXPECT_EQ(components[1], (std::vector<uint32_t>{2, 3}));
}

TEST(ImageGraph, InducedSubgraphKeepsInternalEdgesOnly) {
  const ImageGraph graph(4, {Pair(0, 1, 10), Pair(1, 2, 5), Pair(2, 3, 7)});
  const ImageGraph sub = graph.Induced({1, 2, 3});
  EXPECT_EQ(sub.NumVertices(), 3u);
  EXPECT_EQ(sub.NumEdges(), 2u);
  EXPECT_DOUBLE_EQ(sub.Degree(0), 5.0);
  EXPECT_DOUBLE_EQ(sub.Degree(1), 12.0);
}

TEST(Clustering, SplitsTwoBlobsAtTheWeakEdges) {
  const uint32_t n = 30;
  const ImageGraph graph(2 * n, TwoBlobs(n, 200, 3));
  ClusteringOptions options;
  options.max_cluster_size = 40;
  ClusteringStats stats;
  const auto clusters = ClusterImageGraph(graph, options, &stats);
  ASSERT_EQ(clusters.size(), 2u);
  ExpectPartition(clusters, 2 * n);
  for (const auto& cluster : clusters) {
    ASSERT_EQ(cluster.size(), n);
    const bool first_blob = cluster.front() < n;
    for (uint32_t v : cluster) EXPECT_EQ(v < n, first_blob) << "vertex " << v;
  }
  EXPECT_DOUBLE_EQ(stats.cut_weight, 5 * 3.0);
  EXPECT_EQ(stats.num_bisections, 1u);
}

TEST(Clustering, FiedlerVectorSeparatesBlobsBySign) {
  const uint32_t n = 12;
  const ImageGraph graph(2 * n, TwoBlobs(n, 100, 1));
  const std::vector<double> f = FiedlerVector(graph, ClusteringOptions());
  ASSERT_EQ(f.size(), 2 * n);
  for (uint32_t v = 1; v < 2 * n; ++v) {
    EXPECT_EQ(f[v] > 0, (v < n) == (f[0] > 0)) << "vertex " << v;
  }
}

TEST(Clustering, SurveyGridClustersAreBoundedBalancedAndCompact) {
  std::mt19937 rng(7);
  const uint32_t rows = 12, cols = 40;  // 480 images
  const ImageGraph graph(rows * cols, SurveyGrid(rows, cols, &rng));
  ClusteringOptions options;
  options.max_cluster_size = 100;
  ClusteringStats stats;
  const auto clusters = ClusterImageGraph(graph, options, &stats);
  ExpectPartition(clusters, rows * cols);
  // 480 -> 240 + 240 -> 4 x 120 -> 8 x ~60 with a 40-60 % window.
  EXPECT_GE(clusters.size(), 5u);
  EXPECT_LE(clusters.size(), 12u);
  for (const auto& cluster : clusters) {
    EXPECT_LE(cluster.size(), 100u);
    EXPECT_GE(cluster.size(), 30u);  // balance: no slivers
  }
  // A spectral cut keeps clusters compact: far less cut weight than a
  // random partition into the same sizes.
  std::vector<uint32_t> perm(rows * cols);
  std::iota(perm.begin(), perm.end(), 0);
  std::shuffle(perm.begin(), perm.end(), rng);
  std::vector<size_t> random_cluster(rows * cols);
  size_t k = 0;
  for (size_t c = 0; c < clusters.size(); ++c) {
    for (size_t i = 0; i < clusters[c].size(); ++i) random_cluster[perm[k++]] = c;
  }
  double random_cut = 0.0;
  for (uint32_t v = 0; v < graph.NumVertices(); ++v) {
    for (const ImageGraphEdge* e = graph.Begin(v); e != graph.End(v); ++e) {
      if (e->vertex > v && random_cluster[e->vertex] != random_cluster[v]) random_cut += e->weight;
    }
  }
  EXPECT_LT(stats.cut_weight, 0.2 * random_cut);
}

TEST(Clustering, DisconnectedComponentsNeverShareACluster) {
  std::mt19937 rng(3);
  std::vector<ImagePair> pairs = SurveyGrid(5, 30, &rng);  // 150 images
  for (const ImagePair& p : SurveyGrid(3, 10, &rng)) {     // + 30 images
    pairs.push_back(Pair(p.image_index1 + 150, p.image_index2 + 150, p.num_inliers));
  }
  const size_t n = 150 + 30 + 2;  // + two isolated images
  const ImageGraph graph(n, pairs);
  ClusteringStats stats;
  const auto clusters = ClusterImageGraph(graph, ClusteringOptions(), &stats);
  ExpectPartition(clusters, n);
  EXPECT_EQ(stats.num_components, 4u);
  std::set<uint32_t> singletons;
  for (const auto& cluster : clusters) {
    EXPECT_LE(cluster.size(), 100u);
    const bool second = cluster.front() >= 150;
    for (uint32_t v : cluster) EXPECT_EQ(v >= 150, second);
    if (cluster.front() >= 180) {
      EXPECT_EQ(cluster.size(), 1u);  // isolated images stay alone
      singletons.insert(cluster.front());
    }
  }
  EXPECT_EQ(singletons, (std::set<uint32_t>{180, 181}));
}

TEST(Clustering, SmallGraphsAndBadOptions) {
  EXPECT_TRUE(ClusterImageGraph(ImageGraph(0, {}), ClusteringOptions()).empty());
  const auto one = ClusterImageGraph(ImageGraph(1, {}), ClusteringOptions());
  ASSERT_EQ(one.size(), 1u);
  ClusteringOptions tiny;
  tiny.max_cluster_size = 2;
  const auto pairs = ClusterImageGraph(
      ImageGraph(5, {Pair(0, 1, 5), Pair(1, 2, 5), Pair(2, 3, 5), Pair(3, 4, 5)}), tiny);
  ExpectPartition(pairs, 5);
  for (const auto& cluster : pairs) EXPECT_LE(cluster.size(), 2u);
  ClusteringOptions bad;
  bad.max_cluster_size = 1;
  EXPECT_THROW(ClusterImageGraph(ImageGraph(3, {}), bad), Error);
}

}  // namespace
}  // namespace deepaat
