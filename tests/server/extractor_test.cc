// The two tiers on loopback with real processes (server/README.md "Two
// tiers"): an index server whose frames are described by a pool of
// `placerec-server --role extractor` processes through one round_robin
// channel with retries, against the loops of the embedded pipeline; the
// pool losing extractors to SIGKILL while robots stream; and an extractor
// that answers malformed descriptions.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <random>
#include <thread>

#include "tests/server/server_test_support.h"
#include "tests/test_certificates.h"
#include "tests/test_data.h"

namespace placerec::testing {
namespace {

// An extractor process on a port of its own, restartable on the same port
// (the index server's target names the ports).
class ExtractorProcess {
 public:
  // `transport`: --insecure (ServerProcess's default) or the TLS options.
  explicit ExtractorProcess(std::vector<std::string> transport = {})
      : port_(UnusedPort()), transport_(std::move(transport)) {}
  bool Start() {
    process_ = std::make_unique<ServerProcess>();
    std::vector<std::string> args = {"--role",    "extractor", "--listen",    "127.0.0.1:" + std::to_string(port_),
                                     "--workers", "1",         "--log-level", "debug"};
    args.insert(args.end(), transport_.begin(), transport_.end());
    return process_->Start(args);
  }
  void Kill() { process_->Kill(); }
  // Frames this process (since its last start) has described.
  int Described() const {
    const std::string log = process_->log();
    int n = 0;
    for (std::size_t at = log.find("described a frame"); at != std::string::npos;
         at = log.find("described a frame", at + 1)) {
      ++n;
    }
    return n;
  }
  std::string address() const { return "127.0.0.1:" + std::to_string(port_); }
  std::string log() const { return process_->log(); }

 private:
  int port_;
  std::vector<std::string> transport_;
  std::unique_ptr<ServerProcess> process_;
};

std::string PoolTarget(const std::vector<std::unique_ptr<ExtractorProcess>>& pool) {
  std::string addresses;
  for (const auto& e : pool) {
    if (!addresses.empty()) addresses += ',';
    addresses += e->address();
  }
  return "ipv4:" + addresses;
}

std::vector<std::unique_ptr<ExtractorProcess>> StartPool(int size) {
  std::vector<std::unique_ptr<ExtractorProcess>> pool;
  for (int i = 0; i < size; ++i) {
    pool.push_back(std::make_unique<ExtractorProcess>());
    EXPECT_TRUE(pool.back()->Start()) << pool.back()->log();
  }
  return pool;
}

std::int64_t StoredScenes(v1::PlaceRecognition::Stub& stub) {
  v1::GetStatsResponse stats;
  const grpc::Status status = stub.GetStats(ContextWithDeadline(10).get(), v1::GetStatsRequest(), &stats);
  EXPECT_TRUE(status.ok()) << status.error_message();
  return stats.scenes();
}

TEST(Extractor, FleetThroughTwoExtractorsFindsTheEmbeddedLoops) {
  PLACEREC_REQUIRE_DATA();
  const std::vector<SequenceFrame> frames = LoadSequence("strecha-768/fleet");
  ASSERT_FALSE(frames.empty());
  // The embedded server finds exactly these (service_test).
  const std::set<IndexPair> embedded = OfflineLoops(frames);
  const auto pool = StartPool(2);
  TempDir dir;
  ServerProcess index;
  ASSERT_TRUE(index.Start({"--db", (dir.path() / "fleet.db").string(), "--extractors", PoolTarget(pool)}))
      << index.log();
  auto stub = Connect(index.address());
  const StreamedLoops streamed = StreamSequence(*stub, frames);
  ASSERT_EQ(streamed.index_of_scene.size(), frames.size());
  EXPECT_EQ(streamed.loops, embedded);
  EXPECT_EQ(StoredScenes(*stub), static_cast<std::int64_t>(frames.size()));
  for (const auto& e : pool) EXPECT_GT(e->Described(), 0) << "round_robin gave this extractor no frame";

  // The thumbnail came from the extractor.
  v1::GetSceneRequest get;
  get.set_scene_id(streamed.index_of_scene.begin()->first);
  get.set_include_thumbnail(true);
  v1::GetSceneResponse scene;
  ASSERT_TRUE(stub->GetScene(ContextWithDeadline(10).get(), get, &scene).ok());
  EXPECT_GT(scene.thumbnail_jpeg().size(), 1000u);
  EXPECT_EQ(index.Terminate(), 0) << index.log();
}

struct RobotFrames {
  std::vector<SequenceFrame> frames;
  std::vector<v1::FrameResult> answers;
};

TEST(Extractor, ExtractorsKilledWhileFourRobotsStreamLoseNoFrame) {
  PLACEREC_REQUIRE_DATA();
  const std::vector<SequenceFrame> castle = LoadSequence("strecha-768/castle-P30");
  const std::vector<SequenceFrame> herz = LoadSequence("strecha-768/Herz-Jesus-P25");
  ASSERT_FALSE(castle.empty());
  ASSERT_FALSE(herz.empty());
  // Four robots, each half of a walk.
  std::vector<RobotFrames> robots(4);
  for (std::size_t i = 0; i < castle.size(); ++i) robots[i < castle.size() / 2 ? 0 : 1].frames.push_back(castle[i]);
  for (std::size_t i = 0; i < herz.size(); ++i) robots[i < herz.size() / 2 ? 2 : 3].frames.push_back(herz[i]);
  std::size_t total = 0;
  for (std::size_t r = 0; r < robots.size(); ++r) {
    for (SequenceFrame& f : robots[r].frames) f.robot = RobotId{"robot" + std::to_string(r)};
    total += robots[r].frames.size();
  }
  const auto pool = StartPool(2);
  TempDir dir;
  ServerProcess index;
  ASSERT_TRUE(index.Start({"--db", (dir.path() / "kill.db").string(), "--extractors", PoolTarget(pool), "--workers",
                           "4"}))
      << index.log();
  auto stub = Connect(index.address());

  std::atomic<int> answered{0};
  std::atomic<int> streaming{static_cast<int>(robots.size())};
  std::vector<std::thread> threads;
  for (RobotFrames& robot : robots) {
    threads.emplace_back([&] {
      robot.answers = StreamRobot(*stub, robot.frames, std::chrono::steady_clock::now(), 0.0, &answered);
      --streaming;
    });
  }
  // An extractor, the two in turn, is killed once 4 more frames are
  // answered (plus 0-300 ms) and restarted on its port: 6 kills by the 30th
  // of the 55 frames, on a machine of any speed.
  constexpr int kKills = 6;
  std::mt19937 random(20261218);
  std::uniform_int_distribution<int> wait_ms(0, 300);
  const auto wait_for_answers = [&](int count) {
    const auto limit = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    while (answered < count && streaming > 0 && std::chrono::steady_clock::now() < limit) {
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    return answered >= count;
  };
  int kills = 0;
  for (; kills < kKills && streaming > 0; ++kills) {
    ASSERT_TRUE(wait_for_answers(answered + 4)) << "no progress for 60 s after kill " << kills;
    std::this_thread::sleep_for(std::chrono::milliseconds(wait_ms(random)));
    ExtractorProcess& victim = *pool[static_cast<std::size_t>(kills % 2)];
    victim.Kill();
    ASSERT_TRUE(victim.Start()) << victim.log();
  }
  for (std::thread& t : threads) t.join();
  EXPECT_EQ(kills, kKills) << "the robots finished before every kill";

  std::set<std::int64_t> scenes;
  for (const RobotFrames& robot : robots) {
    ASSERT_EQ(robot.answers.size(), robot.frames.size()) << "a frame was not answered";
    for (const v1::FrameResult& answer : robot.answers) {
      EXPECT_TRUE(answer.has_result()) << "frame " << answer.sequence() << ": " << answer.error().message();
      if (answer.has_result()) scenes.insert(answer.result().scene_id());
    }
  }
  EXPECT_EQ(scenes.size(), total) << "every frame acknowledged with a scene of its own";
  EXPECT_EQ(StoredScenes(*stub), static_cast<std::int64_t>(total)) << "every frame stored exactly once";
  for (const std::int64_t scene : scenes) {
    v1::GetSceneRequest get;
    get.set_scene_id(scene);
    v1::GetSceneResponse answer;
    EXPECT_TRUE(stub->GetScene(ContextWithDeadline(10).get(), get, &answer).ok()) << "acknowledged scene " << scene;
  }
  // Throughput recovered: the extractors restarted last took frames again.
  for (const auto& e : pool) EXPECT_GT(e->Described(), 0) << "a restarted extractor got no frame: " << e->log();
  EXPECT_EQ(index.Terminate(), 0) << index.log();
}

// The tiers over mutual TLS: the index server's client certificate of the
// extractor's CA gets the frame described; one of another CA gets nothing.
TEST(Extractor, MutualTlsBetweenTheTiers) {
  PLACEREC_REQUIRE_DATA();
  const std::vector<SequenceFrame> frames = LoadSequence("strecha-768/castle-P30");
  ASSERT_FALSE(frames.empty());
  TempDir dir;
  TestCertificates certs;
  const std::string error = MakeTestCertificates(dir.path(), certs);
  ASSERT_TRUE(error.empty()) << error;
  ExtractorProcess extractor({"--tls-cert", certs.server_cert.string(), "--tls-key", certs.server_key.string(),
                              "--tls-client-ca", certs.ca.string()});
  ASSERT_TRUE(extractor.Start()) << extractor.log();
  const auto index_with = [&](const std::filesystem::path& cert, const std::filesystem::path& key,
                              const std::string& db, ServerProcess& index) {
    return index.Start({"--db", (dir.path() / db).string(), "--extractors", "ipv4:" + extractor.address(),
                        "--extractor-ca", certs.ca.string(), "--extractor-cert", cert.string(), "--extractor-key",
                        key.string(), "--extractor-timeout", "3"});
  };
  v1::SubmitImageResponse response;
  ServerProcess trusted;
  ASSERT_TRUE(index_with(certs.client_cert, certs.client_key, "trusted.db", trusted)) << trusted.log();
  const grpc::Status described =
      Connect(trusted.address())->SubmitImage(ContextWithDeadline(30).get(), FrameRequestOf(frames[0]), &response);
  EXPECT_TRUE(described.ok()) << described.error_message();
  EXPECT_EQ(trusted.Terminate(), 0) << trusted.log();

  ServerProcess rogue;
  ASSERT_TRUE(index_with(certs.rogue_cert, certs.rogue_key, "rogue.db", rogue)) << rogue.log();
  auto stub = Connect(rogue.address());
  const grpc::Status refused = stub->SubmitImage(ContextWithDeadline(30).get(), FrameRequestOf(frames[0]), &response);
  EXPECT_TRUE(refused.error_code() == grpc::StatusCode::DEADLINE_EXCEEDED ||
              refused.error_code() == grpc::StatusCode::UNAVAILABLE)
      << refused.error_code() << " " << refused.error_message();
  EXPECT_EQ(StoredScenes(*stub), 0);
  EXPECT_EQ(extractor.Described(), 1) << "only the trusted index server's frame was described";
  EXPECT_EQ(rogue.Terminate(), 0) << rogue.log();
}

}  // namespace
}  // namespace placerec::testing
