// `placerec eval` as a user runs it, on castle-P30: the recall ledger's
// stage counts add up to the loop frames, its rows agree with the counts
// and with the recall reported, and the sift-ransac peer runs beside ours
// and finds the castle's loops; the precision-recall PNG is written; a
// shuffled order is scored against its renumbered ground truth; the
// precision-recall sweep of ours reaches below its default threshold, over
// exactly the loops a lower --min-score reports.
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <string>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "tests/clients/cli_runner.h"
#include "tests/clients/json_lines.h"
#include "tests/test_data.h"

namespace placerec::testing {
namespace {

TEST(EvalCommand, LedgerAddsUpAndThePeerRunsBeside) {
  PLACEREC_REQUIRE_DATA();
  const std::string sequence = *DataRoot() + "/strecha-768/castle-P30/sequence.txt";
  const std::filesystem::path png = std::filesystem::temp_directory_path() / ("eval_test_pr_" + std::to_string(::getpid()) + ".png");
  const CliResult r = RunCli("placerec", {"eval", "--sequence", sequence, "--baseline", "sift-ransac", "--explain",
                                          "--pr-curve", png.string(), "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Struct report = JsonObject(r.out);
  const ListValue& methods = List(report, "methods");
  ASSERT_EQ(methods.values_size(), 2);
  const Struct& ours = methods.values(0).struct_value();
  const Struct& peer = methods.values(1).struct_value();
  EXPECT_EQ(Text(ours, "name"), "ours");
  EXPECT_EQ(Text(peer, "name"), "sift-ransac");
  EXPECT_GE(Number(peer, "recall_at_full_precision"), 0.85);
  EXPECT_LE(Number(ours, "stored_fraction"), 0.35);
  EXPECT_DOUBLE_EQ(Number(peer, "stored_fraction"), 1.0);

  const Struct& ledger = Object(report, "ledger");
  double total = 0;
  for (const auto& [stage, count] : Object(ledger, "stages").fields()) total += count.number_value();
  EXPECT_EQ(total, Number(ours, "loop_frames"));
  const ListValue& frames = List(ledger, "frames");
  EXPECT_EQ(frames.values_size(), static_cast<int>(Number(ours, "loop_frames")));
  std::map<std::string, int> rows;
  for (const auto& row : frames.values()) ++rows[Text(row.struct_value(), "stage")];
  for (const auto& [stage, count] : Object(ledger, "stages").fields()) {
    EXPECT_EQ(rows[stage], static_cast<int>(count.number_value())) << stage;
  }
  EXPECT_EQ(rows["found at 100% precision"],
            static_cast<int>(Number(ours, "recall_at_full_precision") * Number(ours, "loop_frames") + 0.5));

  const cv::Mat curve = cv::imread(png.string());
  EXPECT_FALSE(curve.empty()) << png;
  std::filesystem::remove(png);
}

TEST(EvalCommand, ExplainWithoutGroundTruthIsRefused) {
  PLACEREC_REQUIRE_DATA();
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / ("eval_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string image = *DataRoot() + "/strecha-768/castle-P30/images/0001.jpg";
  {
    std::ofstream seq(dir / "sequence.txt");
    seq << "0 " << image << " r1 0\n";
  }
  const CliResult r = RunCli("placerec", {"eval", "--sequence", (dir / "sequence.txt").string(), "--explain"});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("need ground truth"), std::string::npos) << r.err;
  std::filesystem::remove_all(dir);
}

// --shuffle: castle-P30 in another order is still scored against its own
// ground truth (renumbered with the frames: were it not, the loops found
// would count false), and a seed that is no number is refused.
TEST(EvalCommand, AShuffledOrderIsScoredAgainstItsRenumberedGroundTruth) {
  PLACEREC_REQUIRE_DATA();
  const std::string sequence = *DataRoot() + "/strecha-768/castle-P30/sequence.txt";
  const CliResult r = RunCli("placerec", {"eval", "--sequence", sequence, "--shuffle", "2", "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Struct report = JsonObject(r.out);
  const Struct& ours = List(report, "methods").values(0).struct_value();
  EXPECT_EQ(Number(ours, "frames"), 30);
  EXPECT_GE(Number(ours, "recall"), 0.8);  // 22 of 23 loop frames on 2026-12-22
  EXPECT_GT(Number(ours, "true"), 10 * Number(ours, "false"));

  const CliResult bad = RunCli("placerec", {"eval", "--sequence", sequence, "--shuffle", "two"});
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("--shuffle"), std::string::npos) << bad.err;
}

// fountain-P11: at the default --min-score ours reports no loop (its two
// loop frames, 57-60 degrees round the fountain, score below it), yet its
// sweep finds one at 100% precision among the loops below the threshold.
// Those are what --min-score 0 reports: the same recall at 100% precision,
// nothing left below.
TEST(EvalCommand, TheSweepCountsTheLoopsALowerThresholdReports) {
  PLACEREC_REQUIRE_DATA();
  const std::string sequence = *DataRoot() + "/strecha-768/fountain-P11/sequence.txt";
  const CliResult by_default = RunCli("placerec", {"eval", "--sequence", sequence, "--json"});
  const CliResult lowered = RunCli("placerec", {"eval", "--sequence", sequence, "--min-score", "0", "--json"});
  ASSERT_EQ(by_default.exit_code, 0) << by_default.err;
  ASSERT_EQ(lowered.exit_code, 0) << lowered.err;
  const Struct report = JsonObject(by_default.out);
  const Struct report_lowered = JsonObject(lowered.out);
  const Struct& ours = List(report, "methods").values(0).struct_value();
  const Struct& ours_lowered = List(report_lowered, "methods").values(0).struct_value();
  EXPECT_EQ(Number(ours, "false"), 0);
  EXPECT_GT(Number(ours, "below_threshold"), 0);
  EXPECT_GT(Number(ours, "recall_at_full_precision"), Number(ours, "recall"));
  EXPECT_LT(Number(ours, "full_precision_threshold"), 0.05);
  EXPECT_EQ(Number(ours_lowered, "loops_reported"), Number(ours, "loops_reported") + Number(ours, "below_threshold"));
  EXPECT_EQ(Number(ours_lowered, "below_threshold"), 0);
  EXPECT_DOUBLE_EQ(Number(ours_lowered, "recall_at_full_precision"), Number(ours, "recall_at_full_precision"));
}

}  // namespace
}  // namespace placerec::testing
