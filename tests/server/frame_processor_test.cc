// The service's frame path without gRPC (server/frame_processor.h), in one
// process so that ThreadSanitizer sees every thread it runs: two robots
// submit real photos from their own threads while a query runs beside
// them; two pipeline workers and two decider threads share a real place
// database and a real SQLite store. Every admitted frame is answered once,
// each robot's scenes come in its submission order, everything answered is
// stored and applied, and a stopped processor admits nothing.
#include "server/frame_processor.h"

#include <chrono>
#include <condition_variable>
#include <future>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "core/places/place_database.h"
#include "storage/store.h"
#include "tests/storage/store_test_support.h"
#include "tests/test_data.h"
#include "tests/test_frames.h"

namespace placerec::server {
namespace {

constexpr int kFramesPerRobot = 5;

std::vector<std::string> Photos(const std::string& set) {
  std::vector<std::string> bytes;
  for (const std::string& path : testing::StrechaImages("strecha-768/" + set)) {
    const std::vector<std::uint8_t> file = testing::ReadFileBytes(path);
    bytes.emplace_back(file.begin(), file.end());
    if (static_cast<int>(bytes.size()) == kFramesPerRobot) break;
  }
  return bytes;
}

// What came back, filled by the callbacks on the processor's threads.
struct Answers {
  std::mutex mutex;
  std::condition_variable changed;
  std::map<std::string, std::vector<Result<FrameOutcome>>> frames;  // by robot, in answer order
  std::vector<Result<QueryOutcome>> queries;
  int loop_listener_calls = 0;

  void AddFrame(const std::string& robot, Result<FrameOutcome> outcome) {
    std::lock_guard lock(mutex);
    frames[robot].push_back(std::move(outcome));
    changed.notify_all();
  }
  bool WaitFor(int frames_expected, int queries_expected) {
    std::unique_lock lock(mutex);
    return changed.wait_for(lock, std::chrono::minutes(10), [&] {
      int n = 0;
      for (const auto& [robot, list] : frames) n += static_cast<int>(list.size());
      return n == frames_expected && static_cast<int>(queries.size()) == queries_expected;
    });
  }
};

// Submits a robot's frames in order, retrying while the processor is full.
void SubmitAll(FrameProcessor& processor, const std::string& robot, const std::vector<std::string>& photos,
               Answers& answers) {
  for (std::size_t i = 0; i < photos.size(); ++i) {
    for (;;) {
      FrameRequest request;
      request.robot = RobotId{robot};
      request.capture_time = 100.0 * static_cast<double>(i + 1);
      request.receive_time = 1.7e9;
      request.image = photos[i];
      const Status admitted = processor.SubmitFrame(
          std::move(request), [&answers, robot](Result<FrameOutcome> r) { answers.AddFrame(robot, std::move(r)); });
      if (admitted.ok()) break;
      ASSERT_EQ(admitted.code(), StatusCode::kResourceExhausted) << admitted.ToString();
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  }
}

TEST(FrameProcessorTest, TwoRobotsAndAQueryAtOnceAreAnsweredInOrderStoredAndApplied) {
  PLACEREC_REQUIRE_DATA();
  const std::vector<std::string> castle = Photos("castle-P30");
  const std::vector<std::string> herz = Photos("Herz-Jesus-P25");
  ASSERT_EQ(castle.size(), static_cast<std::size_t>(kFramesPerRobot));
  ASSERT_EQ(herz.size(), static_cast<std::size_t>(kFramesPerRobot));

  testing::TempDir dir;
  std::unique_ptr<Store> store = testing::OpenStore(testing::OptionsAt(dir.File("fp.db")));
  ASSERT_NE(store, nullptr);
  PlaceDatabase database{PlaceDatabaseOptions{}};
  Answers answers;
  FrameProcessorOptions options;
  options.queue_depth = 2;  // small: the submitters meet RESOURCE_EXHAUSTED and retry
  FrameProcessor processor(options, database, *store, [&](const std::vector<LoopRecord>&) {
    std::lock_guard lock(answers.mutex);
    ++answers.loop_listener_calls;
  });

  std::thread robot_a([&] { SubmitAll(processor, "a", castle, answers); });
  std::thread robot_b([&] { SubmitAll(processor, "b", herz, answers); });
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  for (;;) {
    QueryRequest query;
    query.image = castle.front();
    const Status admitted = processor.SubmitQuery(std::move(query), [&](Result<QueryOutcome> r) {
      std::lock_guard lock(answers.mutex);
      answers.queries.push_back(std::move(r));
      answers.changed.notify_all();
    });
    if (admitted.ok()) break;
    ASSERT_EQ(admitted.code(), StatusCode::kResourceExhausted) << admitted.ToString();
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  robot_a.join();
  robot_b.join();
  ASSERT_TRUE(answers.WaitFor(2 * kFramesPerRobot, 1)) << "not every admitted request was answered";

  std::lock_guard lock(answers.mutex);
  for (const auto& [robot, outcomes] : answers.frames) {
    ASSERT_EQ(outcomes.size(), static_cast<std::size_t>(kFramesPerRobot)) << robot;
    SceneId previous;
    for (const Result<FrameOutcome>& outcome : outcomes) {
      ASSERT_TRUE(outcome.ok()) << robot << ": " << outcome.status().ToString();
      EXPECT_GT(outcome->scene, previous) << robot << ": answered out of its submission order";
      previous = outcome->scene;
      EXPECT_GT(outcome->counts.salient_objects, 0);
    }
  }
  ASSERT_TRUE(answers.queries.front().ok()) << answers.queries.front().status().ToString();
  EXPECT_EQ(answers.loop_listener_calls, 2 * kFramesPerRobot);  // once per stored frame
  EXPECT_EQ(database.stats().scenes, static_cast<std::size_t>(2 * kFramesPerRobot));
  EXPECT_EQ(testing::ReadAll(*store).size(), static_cast<std::size_t>(2 * kFramesPerRobot));

  processor.Shutdown(Clock::now() + std::chrono::seconds(5));
  EXPECT_EQ(processor.in_flight(), 0);  // a request leaves the count just before its callback
  FrameRequest late;
  late.robot = RobotId{"a"};
  late.capture_time = 1e6;
  late.image = castle.front();
  EXPECT_EQ(processor.SubmitFrame(std::move(late), [](Result<FrameOutcome>) { FAIL() << "a refused frame's callback ran"; })
                .code(),
            StatusCode::kUnavailable);
}

// Issue 17's per-robot caps. A frame is in flight from admission until just
// before its callback; a worker asks the caller whether it has gone before
// the pipeline, so a `cancelled` that waits keeps the frame in flight as long
// as the test needs.
class RobotCapsTest : public ::testing::Test {
 protected:
  FrameRequest Frame(const std::string& robot, double capture_time) const {
    FrameRequest request;
    request.robot = RobotId{robot};
    request.capture_time = capture_time;
    request.receive_time = 1.7e9;
    request.image = image_;
    return request;
  }
  std::unique_ptr<FrameProcessor> Processor(const FrameProcessorOptions& options) {
    return std::make_unique<FrameProcessor>(options, database_, *store_, [](const std::vector<LoopRecord>&) {});
  }

  testing::TempDir dir_;
  std::unique_ptr<Store> store_ = testing::OpenStore(testing::OptionsAt(dir_.File("caps.db")));
  PlaceDatabase database_{PlaceDatabaseOptions{}};

 private:
  const std::vector<std::uint8_t> bytes_ =
      testing::MakeFrame({640, 480}, testing::FrameContent::kNoise, ".jpg").bytes;
  const std::string image_{bytes_.begin(), bytes_.end()};
};

TEST_F(RobotCapsTest, ARobotAtItsFramesInFlightIsRefusedAndOthersAreNot) {
  ASSERT_NE(store_, nullptr);
  FrameProcessorOptions options;
  options.max_robot_in_flight = 1;
  std::unique_ptr<FrameProcessor> processor = Processor(options);
  std::promise<void> release;
  std::shared_future<void> released = release.get_future().share();
  FrameRequest held = Frame("r", 1.0);
  held.caller.cancelled = [released] {
    released.wait();
    return false;
  };
  std::promise<Status> first_answer;
  ASSERT_TRUE(processor->SubmitFrame(std::move(held), [&](Result<FrameOutcome> r) {
    first_answer.set_value(r.status());
  }).ok());
  const Status second = processor->SubmitFrame(Frame("r", 2.0), [](Result<FrameOutcome>) {
    FAIL() << "a refused frame's callback ran";
  });
  EXPECT_EQ(second.code(), StatusCode::kResourceExhausted);
  EXPECT_NE(second.message().find("robot r has 1 frames in flight"), std::string::npos) << second.ToString();
  std::promise<Status> other_answer;
  EXPECT_TRUE(processor->SubmitFrame(Frame("other", 1.0), [&](Result<FrameOutcome> r) {
    other_answer.set_value(r.status());
  }).ok()) << "the cap is per robot";
  release.set_value();
  EXPECT_TRUE(first_answer.get_future().get().ok());
  EXPECT_TRUE(other_answer.get_future().get().ok());
  // Its answer given, the robot's place is free at once.
  std::promise<Status> third_answer;
  EXPECT_TRUE(processor->SubmitFrame(Frame("r", 3.0), [&](Result<FrameOutcome> r) {
    third_answer.set_value(r.status());
  }).ok());
  EXPECT_TRUE(third_answer.get_future().get().ok());
  processor->Shutdown(Clock::now() + std::chrono::seconds(30));
  EXPECT_EQ(processor->in_flight(), 0);
}

TEST_F(RobotCapsTest, ARobotOverItsRateIsRefusedAndOthersAreNot) {
  ASSERT_NE(store_, nullptr);
  FrameProcessorOptions options;
  options.max_robot_rate = 0.001;  // a burst of one, then one frame every 1000 s
  std::unique_ptr<FrameProcessor> processor = Processor(options);
  std::promise<Status> first_answer;
  std::promise<Status> other_answer;
  ASSERT_TRUE(processor->SubmitFrame(Frame("r", 1.0), [&](Result<FrameOutcome> r) {
    first_answer.set_value(r.status());
  }).ok());
  EXPECT_TRUE(first_answer.get_future().get().ok());
  const Status second = processor->SubmitFrame(Frame("r", 2.0), [](Result<FrameOutcome>) {
    FAIL() << "a refused frame's callback ran";
  });
  EXPECT_EQ(second.code(), StatusCode::kResourceExhausted);
  EXPECT_NE(second.message().find("robot r is over its rate"), std::string::npos) << second.ToString();
  EXPECT_TRUE(processor->SubmitFrame(Frame("other", 1.0), [&](Result<FrameOutcome> r) {
    other_answer.set_value(r.status());
  }).ok());
  EXPECT_TRUE(other_answer.get_future().get().ok());
  processor->Shutdown(Clock::now() + std::chrono::seconds(30));
}

}  // namespace
}  // namespace placerec::server
