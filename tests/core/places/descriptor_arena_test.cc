// DescriptorArena: copies keep their contents whatever comes after them,
// across chunks, for copies larger than a chunk and for views of a matrix;
// released blocks are reused and the arena stops growing under churn;
// adopted file mappings are read at random and read ahead where asked.
#include "core/places/descriptor_arena.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <memory>
#include <random>
#include <thread>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "tests/process_memory_view.h"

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

// A file of random descriptor rows, written durably and then dropped from
// the page cache, mapped read-only as storage maps its descriptor file.
class DroppedFileMapping {
 public:
  explicit DroppedFileMapping(std::size_t bytes) : bytes_(bytes) {
    char name[] = "/tmp/placerec-arena-test-XXXXXX";
    fd_ = mkstemp(name);
    if (fd_ < 0) return;
    unlink(name);
    std::mt19937 rng(15);
    const cv::Mat rows = RandomRows(static_cast<int>(bytes / 128), rng);
    if (pwrite(fd_, rows.data, bytes, 0) != static_cast<ssize_t>(bytes) || fdatasync(fd_) != 0) return;
    posix_fadvise(fd_, 0, static_cast<off_t>(bytes), POSIX_FADV_DONTNEED);  // clean pages: dropped
    void* data = mmap(nullptr, bytes, PROT_READ, MAP_SHARED, fd_, 0);
    if (data != MAP_FAILED) data_ = static_cast<unsigned char*>(data);
  }
  ~DroppedFileMapping() {
    if (data_ != nullptr) munmap(data_, bytes_);
    if (fd_ >= 0) close(fd_);
  }
  DroppedFileMapping(const DroppedFileMapping&) = delete;
  DroppedFileMapping& operator=(const DroppedFileMapping&) = delete;

  const unsigned char* data() const { return data_; }
  // `rows` rows from byte `offset`, as a rebuilt object's view into the mapping.
  cv::Mat Rows(std::size_t offset, int rows) const {
    return cv::Mat(rows, 128, CV_8U, const_cast<unsigned char*>(data_ + offset));
  }

 private:
  std::size_t bytes_;
  int fd_ = -1;
  unsigned char* data_ = nullptr;
};

// Waits, at most 10 s, until every page `m` lies on is in the page cache.
bool BecomesResident(const cv::Mat& m) {
  const std::size_t bytes = m.total() * m.elemSize();
  const std::size_t page = static_cast<std::size_t>(sysconf(_SC_PAGESIZE));
  const std::size_t pages = (reinterpret_cast<std::uintptr_t>(m.data) % page + bytes + page - 1) / page;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (testing::ResidentPages(m.data, bytes) < pages) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return true;
}

TEST(DescriptorArena, AdviseRandomReadsMarksTheMapping) {
  const DroppedFileMapping file(std::size_t{1} << 20);
  ASSERT_NE(file.data(), nullptr);
  EXPECT_THAT(testing::MappingFlags(file.data()), ::testing::Not(::testing::Contains("rr")));
  AdviseRandomReads(ExternalDescriptorMemory{nullptr, file.data(), std::size_t{1} << 20});
  EXPECT_THAT(testing::MappingFlags(file.data()), ::testing::Contains("rr"));
  EXPECT_THAT(testing::MappingFlags(file.data()), ::testing::Contains("rd"));  // the flags were read at all
}

// The pages of the matrices asked for arrive without being touched, and
// only those: the stretches between them stay out of the page cache.
TEST(DescriptorArena, ReadAheadBringsInTheAdoptedPagesOfTheMatricesAskedForOnly) {
  constexpr std::size_t kBytes = std::size_t{4} << 20;
  const DroppedFileMapping file(kBytes);
  ASSERT_NE(file.data(), nullptr);
  ExternalDescriptorMemory memory{nullptr, file.data(), kBytes};
  AdviseRandomReads(memory);
  DescriptorArena arena(DescriptorArenaOptions{kMiB, true});
  arena.Adopt(memory);
  std::mt19937 rng(16);
  const cv::Mat own = arena.Copy(RandomRows(30, rng));  // anonymous: skipped
  const cv::Mat first = file.Rows(kMiB / 2 + 64, 40);    // 5 KB across two or three pages
  const cv::Mat second = file.Rows(2 * kMiB + 128, 40);
  const cv::Mat between = file.Rows(kMiB + kMiB / 2, 512);  // 64 KB asked for by nobody
  if (testing::ResidentPages(file.data(), kBytes) != 0) {
    GTEST_SKIP() << "the file system under /tmp keeps a file's pages in memory (tmpfs?): nothing to read ahead";
  }
  const cv::Mat empty;
  arena.ReadAhead({&own, &first, &empty, &second});
  EXPECT_TRUE(BecomesResident(first));
  EXPECT_TRUE(BecomesResident(second));
  EXPECT_EQ(testing::ResidentPages(between.data, between.total()), 0u);
  EXPECT_LE(testing::ResidentPages(file.data(), kBytes), 8u);  // the two views' pages, nothing around them
}

}  // namespace
}  // namespace placerec
