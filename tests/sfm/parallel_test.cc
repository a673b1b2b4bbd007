#include <gtest/gtest.h>

#include <mutex>
#include <set>
#include <thread>
#include <utility>
#include <vector>

#include "colmap_ext/util/threading.h"

namespace deepaat {
namespace {

using Chunks = std::set<std::pair<size_t, size_t>>;

Chunks FreeParallelForChunks(size_t n, int num_threads) {
  std::mutex mutex;
  Chunks chunks;
  ParallelFor(n, num_threads, [&](size_t begin, size_t end) {
    std::lock_guard<std::mutex> lock(mutex);
    chunks.emplace(begin, end);
  });
  return chunks;
}

// The network's reductions depend on the split (docs/network.md): a team
// must cut [0, n) exactly where ParallelFor does.
TEST(ThreadTeam, SplitsRowsExactlyAsParallelFor) {
  for (int threads : {1, 2, 3, 4}) {
    ThreadTeam team(threads);
    for (size_t n : {0, 1, 255, 256, 257, 511, 512, 1000, 100003}) {
      std::mutex mutex;
      Chunks chunks;
      team.ParallelFor(n, [&](size_t begin, size_t end) {
        std::lock_guard<std::mutex> lock(mutex);
        chunks.emplace(begin, end);
      });
      EXPECT_EQ(chunks, FreeParallelForChunks(n, threads)) << threads << " threads, n = " << n;
    }
  }
}

TEST(ThreadTeam, RunsEveryTaskOnceOnDistinctThreadsTheCallerFirst) {
  ThreadTeam team(3);
  for (int round = 0; round < 200; ++round) {  // a team is reused for many loops
    std::vector<std::thread::id> ran_on(3);
    std::vector<int> count(3, 0);
    team.Run(3, [&](int task) {
      ++count[task];
      ran_on[task] = std::this_thread::get_id();
    });
    ASSERT_EQ(count, std::vector<int>({1, 1, 1})) << "round " << round;
    EXPECT_EQ(ran_on[0], std::this_thread::get_id());
    EXPECT_EQ(std::set<std::thread::id>(ran_on.begin(), ran_on.end()).size(), 3u);
  }
}

TEST(ThreadTeam, ChunkIndicesCoverTheRangeInOrder) {
  ThreadTeam team(2);
  std::vector<std::pair<size_t, size_t>> by_chunk(2, {0, 0});
  team.ParallelForChunks(1000, [&](int chunk, size_t begin, size_t end) {
    by_chunk[chunk] = {begin, end};
  });
  EXPECT_EQ(by_chunk[0], std::make_pair(size_t{0}, size_t{500}));
  EXPECT_EQ(by_chunk[1], std::make_pair(size_t{500}, size_t{1000}));
}

TEST(ThreadTeam, ATeamOfOneRunsInlineAndFewerTasksThanThreadsAreFine) {
  ThreadTeam single(1);
  std::thread::id ran_on;
  single.Run(4, [&](int) { ran_on = std::this_thread::get_id(); });
  EXPECT_EQ(ran_on, std::this_thread::get_id());
  ThreadTeam team(4);
  int sum = 0;
  std::mutex mutex;
  team.Run(2, [&](int task) {
    std::lock_guard<std::mutex> lock(mutex);
    sum += task + 1;
  });
  EXPECT_EQ(sum, 3);
}

}  // namespace
}  // namespace deepaat
