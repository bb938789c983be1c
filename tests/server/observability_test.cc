// What operators and load balancers look at: the health service, the
// Prometheus endpoint, and a caller's deadline honoured (a frame whose
// caller has gone is dropped, not stored).
#include <gtest/gtest.h>

#include <regex>
#include <thread>

#include "grpc/health/v1/health.grpc.pb.h"
#include "tests/server/server_test_support.h"
#include "tests/server/web_test_support.h"
#include "tests/test_data.h"

namespace placerec::testing {
namespace {

// The metrics port the server logged at start-up ("metrics on port N").
int MetricsPort(const std::string& log) {
  std::smatch m;
  return std::regex_search(log, m, std::regex("metrics on port ([0-9]+)")) ? std::stoi(m[1]) : 0;
}

// GET /metrics over a plain socket to 127.0.0.1.
std::string FetchMetrics(int port) {
  return RawHttpExchange(port, "GET /metrics HTTP/1.0\r\nHost: 127.0.0.1\r\n\r\n");
}

TEST(Observability, HealthMetricsAndDeadlines) {
  PLACEREC_REQUIRE_DATA();
  const std::vector<SequenceFrame> frames = LoadSequence("strecha-768/castle-P30");
  ASSERT_FALSE(frames.empty());
  TempDir dir;
  ServerProcess server;
  ASSERT_TRUE(server.Start({"--db", (dir.path() / "m.db").string()})) << server.log();

  auto health = grpc::health::v1::Health::NewStub(grpc::CreateChannel(server.address(), grpc::InsecureChannelCredentials()));
  grpc::health::v1::HealthCheckRequest check;
  grpc::health::v1::HealthCheckResponse serving;
  ASSERT_TRUE(health->Check(ContextWithDeadline(10).get(), check, &serving).ok());
  EXPECT_EQ(serving.status(), grpc::health::v1::HealthCheckResponse::SERVING);
  check.set_service("placerec.v1.PlaceRecognition");
  ASSERT_TRUE(health->Check(ContextWithDeadline(10).get(), check, &serving).ok());
  EXPECT_EQ(serving.status(), grpc::health::v1::HealthCheckResponse::SERVING);

  // A deadline that passes while the frame waits or runs: not stored.
  auto stub = Connect(server.address());
  v1::SubmitImageResponse response;
  const grpc::Status late = stub->SubmitImage(ContextWithDeadline(0.02).get(), FrameRequestOf(frames[0]), &response);
  EXPECT_EQ(late.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED) << late.error_message();
  std::this_thread::sleep_for(std::chrono::seconds(1));  // longer than the frame would take
  v1::GetStatsResponse stats;
  ASSERT_TRUE(stub->GetStats(ContextWithDeadline(10).get(), v1::GetStatsRequest(), &stats).ok());
  EXPECT_EQ(stats.scenes(), 0) << "a frame whose caller had gone was stored";
  ASSERT_TRUE(stub->SubmitImage(ContextWithDeadline(30).get(), FrameRequestOf(frames[1]), &response).ok());

  const int port = MetricsPort(server.log());
  ASSERT_GT(port, 0) << server.log();
  const std::string metrics = FetchMetrics(port);
  EXPECT_NE(metrics.find("placerec_requests_total{code=\"OK\",method=\"SubmitImage\"} 1"), std::string::npos)
      << metrics.substr(0, 2000);
  EXPECT_NE(metrics.find("placerec_requests_total{code=\"OK\",method=\"GetStats\"} 1"), std::string::npos);
  EXPECT_NE(metrics.find("placerec_stage_seconds_count{stage=\"sift\"} 1"), std::string::npos);
  EXPECT_NE(metrics.find("placerec_commit_seconds_count 1"), std::string::npos);
  EXPECT_NE(metrics.find("placerec_sqlite_memory_bytes " + std::to_string(stats.sqlite_memory_bytes())),
            std::string::npos)
      << "the gauge is what GetStats read";
  EXPECT_GT(stats.sqlite_memory_bytes(), 0);
  EXPECT_EQ(server.Terminate(), 0) << server.log();
}

}  // namespace
}  // namespace placerec::testing
