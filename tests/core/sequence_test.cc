// The sequence and pair-file parsers: the real castle-P30 files, and every
// kind of malformed line rejected with its line number.
#include "core/sequence.h"

#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "tests/test_data.h"

namespace placerec {
namespace {

using ::testing::HasSubstr;

std::string Castle() { return *testing::DataRoot() + "/strecha-768/castle-P30"; }

TEST(SequenceOnData, CastleSequenceHasThirtyFramesTenSecondsApart) {
  PLACEREC_REQUIRE_DATA();
  Result<std::vector<SequenceFrame>> frames = ReadSequence(Castle() + "/sequence.txt");
  ASSERT_TRUE(frames.ok()) << frames.status().ToString();
  ASSERT_EQ(frames->size(), 30u);
  for (int i = 0; i < 30; ++i) {
    const SequenceFrame& f = (*frames)[i];
    EXPECT_EQ(f.index, i);
    EXPECT_EQ(f.robot.value, "r1");
    EXPECT_DOUBLE_EQ(f.time, 10.0 * i);
    // Resolved against the sequence's folder, so it opens from anywhere.
    EXPECT_TRUE(std::filesystem::is_regular_file(f.path)) << f.path;
  }
  EXPECT_EQ(std::filesystem::path((*frames)[7].path).filename(), "0007.jpg");
}

TEST(SequenceOnData, CastlePairFilesAreOrderedDisjointAndInRange) {
  PLACEREC_REQUIRE_DATA();
  Result<PairSet> gt = ReadPairs(Castle() + "/gt_pairs.txt");
  Result<PairSet> ambiguous = ReadPairs(Castle() + "/ambiguous_pairs.txt");
  ASSERT_TRUE(gt.ok()) << gt.status().ToString();
  ASSERT_TRUE(ambiguous.ok()) << ambiguous.status().ToString();
  EXPECT_FALSE(gt->empty());
  EXPECT_FALSE(ambiguous->empty());
  EXPECT_TRUE(gt->contains({0, 1}));  // frame 0 overlaps frames 1-13 (data README)
  for (const PairSet* set : {&*gt, &*ambiguous}) {
    for (const auto& [i, j] : *set) {
      EXPECT_LT(i, j);
      EXPECT_GE(i, 0);
      EXPECT_LT(j, 30);
    }
  }
  for (const auto& pair : *ambiguous) EXPECT_FALSE(gt->contains(pair)) << pair.first << " " << pair.second;
}

TEST(SequenceOnData, FleetPathsLeaveTheFolderAndTwoRobotsTakePart) {
  PLACEREC_REQUIRE_DATA();
  Result<std::vector<SequenceFrame>> frames =
      ReadSequence(*testing::DataRoot() + "/strecha-768/fleet/sequence.txt");
  ASSERT_TRUE(frames.ok()) << frames.status().ToString();
  ASSERT_EQ(frames->size(), 66u);
  std::set<std::string> robots;
  for (const SequenceFrame& f : *frames) {
    robots.insert(f.robot.value);
    EXPECT_TRUE(std::filesystem::is_regular_file(f.path)) << f.path;  // "../Herz-Jesus-P25/..."
  }
  EXPECT_EQ(robots, (std::set<std::string>{"alpha", "bravo"}));
}

TEST(ParseSequence, SkipsCommentsAndBlankLinesAndJoinsTheBaseFolder) {
  const std::string text =
      "# index path robot_id t_seconds\n"
      "\n"
      "   \t\n"
      "  # an indented comment\n"
      "0 images/a.jpg r1 0.5\r\n"  // CRLF files parse the same
      "7\t/abs/b.png   r2\t1e1\n"
      "3 c.jpg r1 -2";              // no final newline; negative times are still times
  Result<std::vector<SequenceFrame>> frames = ParseSequence(text, "/data/seq");
  ASSERT_TRUE(frames.ok()) << frames.status().ToString();
  ASSERT_EQ(frames->size(), 3u);
  EXPECT_EQ((*frames)[0].index, 0);
  EXPECT_EQ((*frames)[0].path, "/data/seq/images/a.jpg");
  EXPECT_EQ((*frames)[0].robot.value, "r1");
  EXPECT_DOUBLE_EQ((*frames)[0].time, 0.5);
  EXPECT_EQ((*frames)[1].index, 7);
  EXPECT_EQ((*frames)[1].path, "/abs/b.png");  // absolute paths are kept
  EXPECT_EQ((*frames)[1].robot.value, "r2");
  EXPECT_DOUBLE_EQ((*frames)[1].time, 10.0);
  EXPECT_EQ((*frames)[2].index, 3);  // line order, not index order
  EXPECT_DOUBLE_EQ((*frames)[2].time, -2.0);
}

TEST(ParseSequence, EmptyBaseFolderKeepsPathsAsWritten) {
  Result<std::vector<SequenceFrame>> frames = ParseSequence("0 ../x/a.jpg r1 0\n", "");
  ASSERT_TRUE(frames.ok());
  EXPECT_EQ((*frames)[0].path, "../x/a.jpg");
}

TEST(ParseSequence, EmptyAndCommentOnlyTextsHaveNoFrames) {
  for (const char* text : {"", "\n\n", "# only a comment\n"}) {
    Result<std::vector<SequenceFrame>> frames = ParseSequence(text, "/d");
    ASSERT_TRUE(frames.ok()) << text;
    EXPECT_TRUE(frames->empty());
  }
}

struct MalformedCase {
  const char* text;
  const char* line;  // "line N" expected in the message
  const char* what;  // and this
};

TEST(ParseSequence, RejectsEveryMalformedLineWithItsNumber) {
  const std::vector<MalformedCase> cases = {
      {"0 a.jpg r1\n", "line 1", "expected 4 fields"},
      {"# c\n0 a.jpg r1 0\n1 b.jpg r1 10 extra\n", "line 3", "found 5"},
      {"x a.jpg r1 0\n", "line 1", "bad frame index 'x'"},
      {"0 a.jpg r1 0\n1.5 b.jpg r1 1\n", "line 2", "bad frame index"},
      {"-1 a.jpg r1 0\n", "line 1", "bad frame index"},
      {"99999999999 a.jpg r1 0\n", "line 1", "bad frame index"},  // overflows int
      {"\n\n0 a.jpg r1 ten\n", "line 3", "bad time 'ten'"},
      {"0 a.jpg r1 1.0s\n", "line 1", "bad time"},
      {"0 a.jpg r1 nan\n", "line 1", "not finite"},
      {"0 a.jpg r1 inf\n", "line 1", "not finite"},
      {"0 a.jpg r1 -inf\n", "line 1", "not finite"},
      {"0 a.jpg r1 1e999\n", "line 1", "bad time"},  // out of range
      {"0 a.jpg r1 0\n# c\n0 b.jpg r1 10\n", "line 3", "duplicate frame index 0"},
  };
  for (const MalformedCase& c : cases) {
    Result<std::vector<SequenceFrame>> frames = ParseSequence(c.text, "/d");
    ASSERT_FALSE(frames.ok()) << c.text;
    EXPECT_EQ(frames.status().code(), StatusCode::kInvalidArgument) << c.text;
    EXPECT_THAT(frames.status().message(), HasSubstr(c.line)) << c.text;
    EXPECT_THAT(frames.status().message(), HasSubstr(c.what)) << c.text;
  }
}

TEST(ParsePairs, StoresEachPairSmallestFirstOnce) {
  Result<PairSet> pairs = ParsePairs("# i j\n3 1\n1 3\n\n 0\t2 \r\n10 4");
  ASSERT_TRUE(pairs.ok()) << pairs.status().ToString();
  EXPECT_EQ(*pairs, (PairSet{{0, 2}, {1, 3}, {4, 10}}));
}

TEST(ParsePairs, RejectsEveryMalformedLineWithItsNumber) {
  const std::vector<MalformedCase> cases = {
      {"0 1\n2\n", "line 2", "expected 2 fields"},
      {"0 1 2\n", "line 1", "found 3"},
      {"# c\n\na 1\n", "line 3", "bad frame index 'a'"},
      {"0 1.0\n", "line 1", "bad frame index '1.0'"},
      {"0 -1\n", "line 1", "bad frame index"},
      {"4 4\n", "line 1", "paired with itself"},
  };
  for (const MalformedCase& c : cases) {
    Result<PairSet> pairs = ParsePairs(c.text);
    ASSERT_FALSE(pairs.ok()) << c.text;
    EXPECT_EQ(pairs.status().code(), StatusCode::kInvalidArgument) << c.text;
    EXPECT_THAT(pairs.status().message(), HasSubstr(c.line)) << c.text;
    EXPECT_THAT(pairs.status().message(), HasSubstr(c.what)) << c.text;
  }
}

class SequenceFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("placerec_sequence_test_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
            "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string Write(const std::string& name, const std::string& text) {
    const std::string path = (dir_ / name).string();
    std::ofstream(path) << text;
    return path;
  }
  std::filesystem::path dir_;
};

TEST_F(SequenceFileTest, ReaderResolvesAgainstTheFilesFolder) {
  const std::string file = Write("sequence.txt", "0 images/a.jpg r1 0\n");
  Result<std::vector<SequenceFrame>> frames = ReadSequence(file);
  ASSERT_TRUE(frames.ok()) << frames.status().ToString();
  EXPECT_EQ((*frames)[0].path, (dir_ / "images/a.jpg").string());
}

TEST_F(SequenceFileTest, ErrorsNameTheFileAndTheLine) {
  const std::string sequence = Write("sequence.txt", "0 a.jpg r1 0\n1 b.jpg r1\n");
  Result<std::vector<SequenceFrame>> frames = ReadSequence(sequence);
  ASSERT_FALSE(frames.ok());
  EXPECT_THAT(frames.status().message(), HasSubstr(sequence + ": line 2:"));
  const std::string pairs = Write("gt_pairs.txt", "0 1\n\n0 x\n");
  Result<PairSet> read = ReadPairs(pairs);
  ASSERT_FALSE(read.ok());
  EXPECT_THAT(read.status().message(), HasSubstr(pairs + ": line 3:"));
}

TEST_F(SequenceFileTest, MissingFilesAndFoldersAreNotFound) {
  const std::string missing = (dir_ / "nope.txt").string();
  EXPECT_EQ(ReadSequence(missing).status().code(), StatusCode::kNotFound);
  EXPECT_THAT(ReadSequence(missing).status().message(), HasSubstr(missing));
  EXPECT_EQ(ReadPairs(missing).status().code(), StatusCode::kNotFound);
  EXPECT_EQ(ReadPairs(dir_.string()).status().code(), StatusCode::kNotFound);
}

}  // namespace
}  // namespace placerec
