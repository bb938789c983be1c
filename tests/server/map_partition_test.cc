// Maps as the partition (issue 16 item 3, server/README.md "Maps"): a
// server keeps the maps it serves apart, refuses a map it does not serve,
// and behind Debian's nginx (docker/nginx/maps.conf.template) each map's
// calls reach its own index server while a map no server serves is refused
// by nginx itself. Real servers and a real nginx on 127.0.0.1.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "tests/nginx_process.h"
#include "tests/server/server_test_support.h"
#include "tests/test_data.h"

namespace placerec::testing {
namespace {

namespace fs = std::filesystem;

const char kCastle[] = "strecha-768/castle-P30";

std::string PhotoOf(const SequenceFrame& frame) {
  const std::vector<std::uint8_t> bytes = ReadFileBytes(frame.path);
  return std::string(bytes.begin(), bytes.end());
}

v1::GetStatsResponse StatsOf(v1::PlaceRecognition::Stub& map) {
  v1::GetStatsResponse stats;
  const grpc::Status s = map.GetStats(ContextWithDeadline(10).get(), v1::GetStatsRequest(), &stats);
  EXPECT_TRUE(s.ok()) << s.error_message();
  return stats;
}

grpc::Status GetStatsStatus(v1::PlaceRecognition::Stub& stub, const std::string& map_id = "") {
  v1::GetStatsRequest request;
  request.set_map_id(map_id);
  v1::GetStatsResponse stats;
  return stub.GetStats(ContextWithDeadline(10).get(), request, &stats);
}

// What an operator of the map sees: its stats, its loops, the places a
// photo of the sequence matches, the sequence's first scene.
struct MapView {
  v1::GetStatsResponse stats;
  int listed_loops = 0;
  int query_candidates = 0;
  grpc::StatusCode first_scene = grpc::StatusCode::UNKNOWN;
};

MapView ViewOf(v1::PlaceRecognition::Stub& map, const std::string& photo, std::int64_t first_scene_id) {
  MapView view;
  view.stats = StatsOf(map);
  v1::ListLoopsResponse loops;
  EXPECT_TRUE(map.ListLoops(ContextWithDeadline(10).get(), v1::ListLoopsRequest(), &loops).ok());
  view.listed_loops = loops.loops_size();
  v1::QueryPlaceRequest query;
  query.set_image(photo);
  v1::QueryPlaceResponse places;
  const grpc::Status queried = map.QueryPlace(ContextWithDeadline(60).get(), query, &places);
  EXPECT_TRUE(queried.ok()) << queried.error_message();
  view.query_candidates = places.candidates_size();
  v1::GetSceneRequest get;
  get.set_scene_id(first_scene_id);
  v1::GetSceneResponse scene;
  view.first_scene = map.GetScene(ContextWithDeadline(10).get(), get, &scene).error_code();
  return view;
}

// The sequence streamed into map `a`, then what maps a and b show: a holds
// every scene and loop of it, b none.
void ExpectFramesOfAOnlyInA(v1::PlaceRecognition::Stub& a, v1::PlaceRecognition::Stub& b) {
  const std::vector<SequenceFrame> frames = LoadSequence(kCastle);
  ASSERT_FALSE(frames.empty());
  const StreamedLoops streamed = StreamSequence(a, frames);
  ASSERT_FALSE(streamed.loops.empty()) << "castle-P30 closes loops";
  const std::string photo = PhotoOf(frames.back());
  const std::int64_t first_scene = streamed.index_of_scene.begin()->first;

  const MapView in_a = ViewOf(a, photo, first_scene);
  EXPECT_EQ(in_a.stats.map_id(), "a");
  EXPECT_EQ(in_a.stats.scenes() + in_a.stats.rehearsed_frames(), static_cast<std::int64_t>(frames.size()));
  EXPECT_GT(in_a.stats.loops(), 0);
  EXPECT_EQ(in_a.listed_loops, in_a.stats.loops());
  EXPECT_GT(in_a.query_candidates, 0);
  EXPECT_EQ(in_a.first_scene, grpc::StatusCode::OK);

  const MapView in_b = ViewOf(b, photo, first_scene);
  EXPECT_EQ(in_b.stats.map_id(), "b");
  EXPECT_EQ(in_b.stats.scenes(), 0);
  EXPECT_EQ(in_b.stats.rehearsed_frames(), 0);
  EXPECT_EQ(in_b.stats.loops(), 0);
  EXPECT_EQ(in_b.stats.robots(), 0);
  EXPECT_EQ(in_b.listed_loops, 0);
  EXPECT_EQ(in_b.query_candidates, 0);
  EXPECT_EQ(in_b.first_scene, grpc::StatusCode::NOT_FOUND);
}

void ExpectRefused(const grpc::Status& status, grpc::StatusCode code, const std::string& message_part) {
  EXPECT_EQ(status.error_code(), code) << status.error_message();
  EXPECT_NE(status.error_message().find(message_part), std::string::npos) << status.error_message();
}

TEST(MapPartition, OneServerKeepsItsMapsApartInTheirOwnFiles) {
  PLACEREC_REQUIRE_DATA();
  TempDir dir;
  ServerProcess server;
  ASSERT_TRUE(server.Start({"--db", (dir.path() / "placerec.db").string(), "--maps", "a,b"})) << server.log();
  auto a = ConnectToMap(server.address(), "a");
  auto b = ConnectToMap(server.address(), "b");
  ExpectFramesOfAOnlyInA(*a, *b);
  EXPECT_EQ(server.Terminate(), 0) << server.log();
  EXPECT_TRUE(fs::exists(dir.path() / "placerec-a.db"));
  EXPECT_TRUE(fs::exists(dir.path() / "placerec-b.db"));
  EXPECT_FALSE(fs::exists(dir.path() / "placerec.db"));

  // Restarted, each map is rebuilt from its own file.
  ASSERT_TRUE(server.Start({"--db", (dir.path() / "placerec.db").string(), "--maps", "b,a"})) << server.log();
  EXPECT_GT(StatsOf(*ConnectToMap(server.address(), "a")).scenes(), 0);
  EXPECT_EQ(StatsOf(*ConnectToMap(server.address(), "b")).scenes(), 0);
  EXPECT_EQ(server.Terminate(), 0) << server.log();
}

TEST(MapPartition, AMapTheServerDoesNotServeIsRefusedByName) {
  TempDir dir;
  ServerProcess server;
  ASSERT_TRUE(server.Start({"--db", (dir.path() / "placerec.db").string(), "--maps", "a,b"})) << server.log();
  ExpectRefused(GetStatsStatus(*ConnectToMap(server.address(), "c")), grpc::StatusCode::NOT_FOUND,
                "map c is not served here (this server serves a, b)");
  ExpectRefused(GetStatsStatus(*Connect(server.address())), grpc::StatusCode::NOT_FOUND, "map default is not served");
  ExpectRefused(GetStatsStatus(*ConnectToMap(server.address(), "a"), "b"), grpc::StatusCode::INVALID_ARGUMENT,
                "the x-placerec-map metadata names map a, the request's map_id b");
  ExpectRefused(GetStatsStatus(*ConnectToMap(server.address(), "A")), grpc::StatusCode::INVALID_ARGUMENT,
                "[a-z0-9-]");
  // The field alone names the map as well as the metadata.
  v1::GetStatsRequest by_field;
  by_field.set_map_id("b");
  v1::GetStatsResponse stats;
  ASSERT_TRUE(Connect(server.address())->GetStats(ContextWithDeadline(10).get(), by_field, &stats).ok());
  EXPECT_EQ(stats.map_id(), "b");

  // A stream's frame for a map not served is answered with its error; the stream goes on.
  auto stub = Connect(server.address());
  grpc::ClientContext context;
  auto stream = stub->StreamFrames(&context);
  v1::SubmitImageRequest frame;
  frame.set_robot_id("r1");
  frame.set_capture_time_us(1);
  frame.set_image(std::string("\xff\xd8\xff", 3) + std::string(100, '\0'));
  frame.set_map_id("c");
  ASSERT_TRUE(stream->Write(frame));
  v1::FrameResult answer;
  ASSERT_TRUE(stream->Read(&answer));
  EXPECT_EQ(answer.error().code(), static_cast<int>(grpc::StatusCode::NOT_FOUND)) << answer.DebugString();
  EXPECT_NE(answer.error().message().find("map c is not served here"), std::string::npos) << answer.DebugString();
  stream->WritesDone();
  EXPECT_TRUE(stream->Finish().ok());
  EXPECT_EQ(server.Terminate(), 0) << server.log();
}

TEST(MapPartition, AServerOfTheDefaultMapServesCallsNamingNone) {
  TempDir dir;
  ServerProcess server;
  ASSERT_TRUE(server.Start({"--db", (dir.path() / "placerec.db").string()})) << server.log();
  EXPECT_EQ(StatsOf(*Connect(server.address())).map_id(), "default");
  EXPECT_TRUE(GetStatsStatus(*Connect(server.address()), "default").ok());
  ExpectRefused(GetStatsStatus(*ConnectToMap(server.address(), "a")), grpc::StatusCode::NOT_FOUND,
                "map a is not served here (this server serves default)");
  EXPECT_EQ(server.Terminate(), 0) << server.log();
  EXPECT_TRUE(fs::exists(dir.path() / "placerec.db"));
}

TEST(MapPartition, BadMapListsAreUsageErrors) {
  TempDir dir;
  for (const std::string maps : {"a,a", "A", "", "a_b", "a,b-"}) {
    ServerProcess server;
    EXPECT_FALSE(server.Start({"--db", (dir.path() / "placerec.db").string(), "--maps", maps})) << maps;
    EXPECT_NE(server.log().find("--maps"), std::string::npos) << maps << ": " << server.log();
  }
}

// The deployment's routes for the test's two index servers, as
// docker/nginx/compose-routes.conf has them for compose.yaml's.
std::string RoutesTo(const std::string& a, const std::string& b) {
  return "upstream placerec_map_a { server " + a + "; keepalive 16; }\n"
         "upstream placerec_map_b { server " + b + "; keepalive 16; }\n"
         "map $placerec_map $placerec_map_upstream { default \"\"; a placerec_map_a; b placerec_map_b; }\n";
}

TEST(MapPartition, NginxSendsEachMapToItsIndexServerAndRefusesTheRest) {
  PLACEREC_REQUIRE_DATA();
  ASSERT_TRUE(fs::exists(NginxBinary())) << NginxBinary() << " is missing: bash scripts/setup.sh installs nginx";
  TempDir dir;
  ServerProcess index_a;
  ServerProcess index_b;
  ASSERT_TRUE(index_a.Start({"--db", (dir.path() / "placerec.db").string(), "--maps", "a"})) << index_a.log();
  ASSERT_TRUE(index_b.Start({"--db", (dir.path() / "placerec.db").string(), "--maps", "b"})) << index_b.log();
  NginxProcess nginx;
  std::ofstream(nginx.dir() / "routes.conf") << RoutesTo(index_a.address(), index_b.address());
  ASSERT_TRUE(nginx.Start(fs::path(PLACEREC_SOURCE_DIR) / "docker/nginx/maps.conf.template",
                          {{"@ROUTES@", (nginx.dir() / "routes.conf").string()}}))
      << nginx.log();

  auto a = ConnectToMap(nginx.address(), "a");
  auto b = ConnectToMap(nginx.address(), "b");
  ExpectFramesOfAOnlyInA(*a, *b);
  // b's own server, asked directly, holds nothing either.
  EXPECT_EQ(StatsOf(*ConnectToMap(index_b.address(), "b")).scenes(), 0);

  // nginx answers itself for a map no server behind it serves.
  ExpectRefused(GetStatsStatus(*ConnectToMap(nginx.address(), "c")), grpc::StatusCode::NOT_FOUND,
                "no index server behind this proxy serves map c");
  ExpectRefused(GetStatsStatus(*Connect(nginx.address())), grpc::StatusCode::NOT_FOUND,
                "no index server behind this proxy serves map default");
  ExpectRefused(GetStatsStatus(*ConnectToMap(nginx.address(), "A")), grpc::StatusCode::NOT_FOUND,
                "serves map -invalid-");
  EXPECT_EQ(index_b.Terminate(), 0) << index_b.log();
  ExpectRefused(GetStatsStatus(*b), grpc::StatusCode::UNAVAILABLE, "the index server of map b is not reachable");
  EXPECT_EQ(nginx.Stop(), 0) << nginx.log();
  EXPECT_EQ(index_a.Terminate(), 0) << index_a.log();
  // Neither server saw the refused calls.
  for (const ServerProcess* index : {&index_a, &index_b}) {
    EXPECT_EQ(index->log().find("refused"), std::string::npos) << index->log();
  }
}

}  // namespace
}  // namespace placerec::testing
