// Overload: more frames offered at once than the server admits
// (workers + queue depth): RESOURCE_EXHAUSTED for the excess at once, the
// admitted ones answered, and the server's memory bounded over rounds.
#include <gtest/gtest.h>

#include <thread>

#include "tests/server/server_test_support.h"
#include "tests/test_data.h"

namespace placerec::testing {
namespace {

TEST(Overload, TheExcessIsRefusedAtOnceAndTheRestAnswered) {
  PLACEREC_REQUIRE_DATA();
  const std::vector<SequenceFrame> frames = LoadSequence("strecha-768/castle-P30");
  ASSERT_GE(frames.size(), 12u);
  TempDir dir;
  ServerProcess server;
  ASSERT_TRUE(server.Start({"--db", (dir.path() / "o.db").string(), "--workers", "1", "--queue-depth", "2"}))
      << server.log();
  auto stub = Connect(server.address());
  constexpr int kOffered = 12;
  constexpr int kRounds = 4;
  std::vector<std::size_t> resident_after_round;
  for (int round = 0; round < kRounds; ++round) {
    std::vector<grpc::Status> statuses(kOffered);
    std::vector<std::thread> robots;
    for (int i = 0; i < kOffered; ++i) {
      robots.emplace_back([&, i] {
        v1::SubmitImageRequest request = FrameRequestOf(frames[static_cast<std::size_t>(i)]);
        request.set_robot_id("robot-" + std::to_string(i));
        request.set_capture_time_us(1'000'000LL * (round + 1));
        v1::SubmitImageResponse response;
        statuses[static_cast<std::size_t>(i)] = stub->SubmitImage(ContextWithDeadline(60).get(), request, &response);
      });
    }
    for (std::thread& t : robots) t.join();
    int ok = 0;
    int exhausted = 0;
    for (const grpc::Status& s : statuses) {
      ok += s.ok();
      exhausted += s.error_code() == grpc::StatusCode::RESOURCE_EXHAUSTED;
      EXPECT_TRUE(s.ok() || s.error_code() == grpc::StatusCode::RESOURCE_EXHAUSTED) << s.error_message();
    }
    EXPECT_GE(ok, 3) << "the admitted frames (1 worker + 2 queued) are answered";
    EXPECT_GT(exhausted, 0) << "12 frames at once cannot all be admitted";
    resident_after_round.push_back(ProcessMemoryKb(server.pid(), "VmRSS"));
  }
  // Memory bounded: refused frames leave nothing behind (a generous margin
  // for allocator noise; unbounded queueing would add ~1 MB per frame held).
  EXPECT_LT(resident_after_round.back(), resident_after_round.front() * 13 / 10 + 20'000)
      << "resident memory grew from " << resident_after_round.front() << " kB to " << resident_after_round.back();
  EXPECT_EQ(server.Terminate(), 0) << server.log();
}

}  // namespace
}  // namespace placerec::testing
