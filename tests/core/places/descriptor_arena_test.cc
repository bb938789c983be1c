// DescriptorArena: copies keep their contents whatever comes after them,
// across chunks, for copies larger than a chunk and for views of a matrix;
// released blocks are reused and the arena stops growing under churn.
#include "core/places/descriptor_arena.h"

#include <cstdint>
#include <memory>
#include <random>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

namespace placerec {
namespace {

constexpr std::size_t kMiB = std::size_t{1} << 20;

cv::Mat RandomRows(int rows, std::mt19937& rng) {
  cv::Mat m(rows, 128, CV_8U);
  std::uniform_int_distribution<int> byte(0, 255);
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < 128; ++c) m.at<std::uint8_t>(r, c) = static_cast<std::uint8_t>(byte(rng));
  }
  return m;
}

bool Equal(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && cv::countNonZero(a != b) == 0;
}

TEST(DescriptorArena, CopiesSurviveLaterCopiesAcrossChunks) {
  DescriptorArena arena(DescriptorArenaOptions{kMiB, true});
  std::mt19937 rng(7);
  std::vector<cv::Mat> originals;
  std::vector<cv::Mat> copies;
  for (int i = 0; i < 400; ++i) {  // about 3 MB: several 1 MB chunks
    originals.push_back(RandomRows(1 + i % 97, rng));
    copies.push_back(arena.Copy(originals.back()));
  }
  for (std::size_t i = 0; i < copies.size(); ++i) {
    ASSERT_TRUE(Equal(originals[i], copies[i])) << i;
    EXPECT_NE(copies[i].data, originals[i].data);
    EXPECT_EQ(reinterpret_cast<std::uintptr_t>(copies[i].data) % 64, 0u) << i;
  }
  EXPECT_GE(arena.mapped_bytes(), 3 * kMiB);
  EXPECT_GE(arena.mapped_bytes(), arena.used_bytes());
}

TEST(DescriptorArena, ACopyLargerThanAChunkGetsItsOwnAndTheChunkKeepsFilling) {
  DescriptorArena arena(DescriptorArenaOptions{kMiB, false});
  std::mt19937 rng(8);
  const cv::Mat small = RandomRows(10, rng);
  const cv::Mat small_copy = arena.Copy(small);
  const cv::Mat big = RandomRows(20000, rng);  // 2.4 MB
  const cv::Mat big_copy = arena.Copy(big);
  const cv::Mat next = arena.Copy(small);
  EXPECT_TRUE(Equal(big, big_copy));
  EXPECT_TRUE(Equal(small, small_copy));
  EXPECT_TRUE(Equal(small, next));
  EXPECT_EQ(next.data, small_copy.data + 10 * 128);  // right after the first: the big copy went elsewhere
}

TEST(DescriptorArena, CopiesAViewRowByRowAndAnEmptyMatrix) {
  DescriptorArena arena(DescriptorArenaOptions{kMiB, true});
  std::mt19937 rng(9);
  const cv::Mat whole = RandomRows(50, rng);
  const cv::Mat view = whole(cv::Rect(16, 5, 64, 20));  // not continuous
  ASSERT_FALSE(view.isContinuous());
  const cv::Mat copy = arena.Copy(view);
  EXPECT_TRUE(copy.isContinuous());
  EXPECT_TRUE(Equal(view, copy));
  const cv::Mat empty = arena.Copy(cv::Mat(0, 128, CV_8U));
  EXPECT_EQ(empty.rows, 0);
  EXPECT_EQ(empty.cols, 128);
}

TEST(DescriptorArena, HoldsItsCopiesOnly) {
  DescriptorArena arena(DescriptorArenaOptions{kMiB, true});
  std::mt19937 rng(10);
  const cv::Mat heap = RandomRows(30, rng);
  const cv::Mat small = arena.Copy(heap);
  const cv::Mat big = arena.Copy(RandomRows(10000, rng));  // its own chunk
  EXPECT_TRUE(arena.Holds(small));
  EXPECT_TRUE(arena.Holds(big));
  EXPECT_TRUE(arena.Holds(big.rowRange(9000, 9001)));
  EXPECT_FALSE(arena.Holds(heap));
  EXPECT_FALSE(arena.Holds(cv::Mat()));
}

TEST(DescriptorArena, AdoptedMemoryIsHeldUncopiedAndKeptAliveWithTheArena) {
  std::mt19937 rng(12);
  const cv::Mat rows = RandomRows(100, rng);
  auto owner = std::make_shared<cv::Mat>(rows.clone());
  const cv::Mat outside = rows.clone();
  {
    DescriptorArena arena(DescriptorArenaOptions{kMiB, true});
    arena.Adopt(ExternalDescriptorMemory{owner, owner->data, owner->total()});
    EXPECT_EQ(owner.use_count(), 2);
    EXPECT_TRUE(arena.Holds(owner->rowRange(40, 60)));
    EXPECT_TRUE(arena.Holds(*owner));
    EXPECT_FALSE(arena.Holds(outside));
    EXPECT_EQ(arena.used_bytes(), 0u);  // nothing was copied
    arena.Adopt(ExternalDescriptorMemory{});  // nothing to adopt: ignored
  }
  EXPECT_EQ(owner.use_count(), 1);  // released with the arena
}

TEST(DescriptorArena, TwoThreadsCopyingAtOnceGetSeparateIntactCopies) {
  DescriptorArena arena(DescriptorArenaOptions{kMiB, true});
  std::vector<cv::Mat> originals[2];
  std::vector<cv::Mat> copies[2];
  std::mt19937 rng(11);
  for (auto& o : originals) {
    for (int i = 0; i < 300; ++i) o.push_back(RandomRows(1 + i % 61, rng));
  }
  std::thread threads[2];
  for (int t = 0; t < 2; ++t) {
    threads[t] = std::thread([&, t] {
      for (const cv::Mat& m : originals[t]) copies[t].push_back(arena.Copy(m));
    });
  }
  for (std::thread& t : threads) t.join();
  for (int t = 0; t < 2; ++t) {
    for (std::size_t i = 0; i < copies[t].size(); ++i) ASSERT_TRUE(Equal(originals[t][i], copies[t][i])) << t << " " << i;
  }
}

TEST(DescriptorArena, AReleasedBlockIsReusedByACopyThatFitsAndNeighboursMerge) {
  DescriptorArena arena(DescriptorArenaOptions{kMiB, false});
  std::mt19937 rng(12);
  const cv::Mat a = arena.Copy(RandomRows(10, rng));
  const cv::Mat b = arena.Copy(RandomRows(10, rng));
  const cv::Mat c = arena.Copy(RandomRows(10, rng));
  const cv::Mat kept = c.clone();
  EXPECT_TRUE(arena.Release(a));
  EXPECT_TRUE(arena.Release(b));  // merges with a's block: 20 rows free in one piece
  EXPECT_EQ(arena.free_bytes(), 20u * 128);
  EXPECT_EQ(arena.used_bytes(), 10u * 128);
  const cv::Mat larger = RandomRows(15, rng);
  const cv::Mat reused = arena.Copy(larger);
  EXPECT_EQ(reused.data, a.data);  // fits only in the merged block
  EXPECT_TRUE(Equal(reused, larger));
  EXPECT_TRUE(Equal(c, kept));  // the neighbour is untouched
  EXPECT_EQ(arena.free_bytes(), 5u * 128);
  EXPECT_FALSE(arena.Release(larger));  // not the arena's
}

TEST(DescriptorArena, AdoptedMemoryIsNeverReleased) {
  auto owner = std::make_shared<std::vector<unsigned char>>(128 * 8);
  DescriptorArena arena(DescriptorArenaOptions{kMiB, false});
  arena.Adopt(ExternalDescriptorMemory{owner, owner->data(), owner->size()});
  const cv::Mat view(8, 128, CV_8U, owner->data());
  EXPECT_FALSE(arena.Release(view));
  EXPECT_EQ(arena.free_bytes(), 0u);
}

TEST(DescriptorArena, AnOversizedCopyIsUnmappedWhenReleased) {
  DescriptorArena arena(DescriptorArenaOptions{kMiB, false});
  std::mt19937 rng(13);
  const cv::Mat big = arena.Copy(RandomRows(20000, rng));
  const std::size_t mapped = arena.mapped_bytes();
  EXPECT_TRUE(arena.Release(big));
  EXPECT_LT(arena.mapped_bytes(), mapped);
  EXPECT_EQ(arena.used_bytes(), 0u);
  EXPECT_FALSE(arena.Holds(big));
}

TEST(DescriptorArena, ChurnAtABoundedSizeStopsMappingNewChunks) {
  DescriptorArena arena(DescriptorArenaOptions{kMiB, false});
  std::mt19937 rng(14);
  std::vector<cv::Mat> live;
  std::size_t mapped_after_warm_up = 0;
  for (int i = 0; i < 20000; ++i) {  // objects of 1-96 rows, at most 300 live (about 1.8 MB)
    live.push_back(arena.Copy(RandomRows(1 + static_cast<int>(rng() % 96), rng)));
    if (live.size() > 300) {
      const std::size_t victim = rng() % live.size();
      ASSERT_TRUE(arena.Release(live[victim]));
      live.erase(live.begin() + static_cast<std::ptrdiff_t>(victim));
    }
    if (i == 2000) mapped_after_warm_up = arena.mapped_bytes();
  }
  EXPECT_LE(arena.mapped_bytes(), mapped_after_warm_up + 2 * kMiB);  // 18,000 more copies, at most two more chunks
  EXPECT_LT(arena.mapped_bytes(), 8 * kMiB);  // without reuse: over 100 MB
}

}  // namespace
}  // namespace placerec
