// The web view's pieces without a server: the query checks and scene ids
// (server/web_request.h), the --http-listen address (server/web_server.h),
// and the JSON the page reads (server/web_json.h), parsed back.
#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>

#include <gtest/gtest.h>

#include "server/web_json.h"
#include "server/web_request.h"
#include "server/web_server.h"

namespace placerec::server {
namespace {

using google::protobuf::Struct;
using google::protobuf::Value;

Struct Parse(const std::string& json) {
  Struct out;
  EXPECT_TRUE(google::protobuf::util::JsonStringToMessage(json, &out).ok()) << json;
  return out;
}

const Value& At(const Struct& s, const std::string& key) {
  static const Value kMissing;
  const auto it = s.fields().find(key);
  EXPECT_NE(it, s.fields().end()) << "no key " << key;
  return it == s.fields().end() ? kMissing : it->second;
}

TEST(WebRequestTest, LoopsQueryDefaultsAndBounds) {
  Result<LoopFilter> plain = ParseLoopsQuery({});
  ASSERT_TRUE(plain.ok());
  EXPECT_EQ(plain->after_id, 0);
  EXPECT_EQ(plain->limit, 100);
  EXPECT_FALSE(plain->newest_first);

  Result<LoopFilter> full = ParseLoopsQuery({{"after", "42"}, {"limit", "500"}, {"order", "newest"}});
  ASSERT_TRUE(full.ok()) << full.status().ToString();
  EXPECT_EQ(full->after_id, 42);
  EXPECT_EQ(full->limit, 500);
  EXPECT_TRUE(full->newest_first);
  EXPECT_FALSE(ParseLoopsQuery({{"order", "oldest"}})->newest_first);
  EXPECT_EQ(ParseLoopsQuery({{"after", "999999999999999"}})->after_id, 999999999999999);
}

TEST(WebRequestTest, LoopsQueryRefusals) {
  const std::vector<std::pair<QueryParams, std::string>> refused = {
      {{{"after", "-1"}}, "after"},
      {{{"after", "abc"}}, "after"},
      {{{"after", ""}}, "after"},
      {{{"after", "1e3"}}, "after"},
      {{{"after", "0x10"}}, "after"},
      {{{"after", " 1"}}, "after"},
      {{{"after", "+1"}}, "after"},
      {{{"after", "1234567890123456"}}, "after"},
      {{{"after", std::string("1\0", 2)}}, "after"},
      {{{"limit", "0"}}, "limit"},
      {{{"limit", "501"}}, "limit"},
      {{{"order", "sideways"}}, "order"},
      {{{"order", ""}}, "order"},
      {{{"after", "1"}, {"after", "2"}}, "more than once"},
      {{{"bogus", "1"}}, "unknown"},
      {{{"", "1"}}, "unknown"},
  };
  for (const auto& [params, says] : refused) {
    const Result<LoopFilter> r = ParseLoopsQuery(params);
    EXPECT_EQ(r.status().code(), StatusCode::kInvalidArgument) << says;
    EXPECT_NE(r.status().message().find(says), std::string::npos) << r.status().message();
    EXPECT_EQ(r.status().message().find("bogus"), std::string::npos) << "an unknown name is not echoed";
  }
}

TEST(WebRequestTest, SceneIdsAndEmptyQueries) {
  EXPECT_EQ(ParseSceneId("27")->value, 27);
  EXPECT_EQ(ParseSceneId("999999999999999")->value, 999999999999999);
  for (const char* bad : {"", "0", "-3", "abc", "12a", "1.5", "1e3", "1234567890123456", "%31", " 7"}) {
    EXPECT_EQ(ParseSceneId(bad).status().code(), StatusCode::kInvalidArgument) << bad;
  }
  EXPECT_TRUE(ExpectNoQuery({}).ok());
  EXPECT_EQ(ExpectNoQuery({{"x", "1"}}).code(), StatusCode::kInvalidArgument);
}

TEST(WebRequestTest, ListenAddresses) {
  const auto parsed = [](const char* text) {
    Result<HttpAddress> a = ParseHttpListen(text);
    EXPECT_TRUE(a.ok()) << text << ": " << a.status().ToString();
    return a.ok() ? a->host + " " + std::to_string(a->port) : std::string();
  };
  EXPECT_EQ(parsed("8080"), "127.0.0.1 8080");  // loopback without a host
  EXPECT_EQ(parsed(":8080"), "127.0.0.1 8080");
  EXPECT_EQ(parsed("0"), "127.0.0.1 0");
  EXPECT_EQ(parsed("0.0.0.0:80"), "0.0.0.0 80");
  EXPECT_EQ(parsed("localhost:9000"), "localhost 9000");
  EXPECT_EQ(parsed("[::1]:8080"), "::1 8080");
  for (const char* bad : {"", "65536", "-1", "host:", "host:abc", "::1:80", "[::1]", "[::1]80", "[]:80", "a:b:c"}) {
    EXPECT_EQ(ParseHttpListen(bad).status().code(), StatusCode::kInvalidArgument) << bad;
  }
}

LoopRecord SampleLoop() {
  LoopRecord loop;
  loop.id = 7;
  loop.query_scene = SceneId{27};
  loop.query_robot = RobotId{"r1"};
  loop.query_capture_time = 270.5;
  loop.found_time = 1765800000.25;
  loop.loop = Loop{SceneId{3}, RobotId{"r1"}, 30.0, 0.42, {{4, 1, 12}, {0, 2, 9}}, 35};
  return loop;
}

TEST(WebJsonTest, LoopsAsTheCliPrintsThem) {
  const Struct json = Parse(LoopsJson({SampleLoop()}));
  const Struct& loop = At(json, "loops").list_value().values(0).struct_value();
  EXPECT_EQ(At(loop, "loop_id").number_value(), 7);
  EXPECT_EQ(At(loop, "scene_id").number_value(), 27);
  EXPECT_EQ(At(loop, "robot_id").string_value(), "r1");
  EXPECT_EQ(At(loop, "capture_time_us").number_value(), 270500000);
  EXPECT_EQ(At(loop, "found_time_us").number_value(), 1765800000250000);  // exact below 2^53
  const Struct& matched = At(loop, "matched").struct_value();
  EXPECT_EQ(At(matched, "scene_id").number_value(), 3);
  EXPECT_DOUBLE_EQ(At(matched, "score").number_value(), 0.42);
  EXPECT_EQ(At(matched, "inliers").number_value(), 35);
  const auto& matches = At(matched, "matches").list_value();
  ASSERT_EQ(matches.values_size(), 2);
  EXPECT_EQ(At(matches.values(0).struct_value(), "query_object").number_value(), 4);
  EXPECT_EQ(At(matches.values(0).struct_value(), "matched_object").number_value(), 1);
  EXPECT_EQ(At(matches.values(0).struct_value(), "correspondences").number_value(), 12);
  EXPECT_EQ(At(Parse(LoopsJson({})), "loops").list_value().values_size(), 0);
}

TEST(WebJsonTest, SceneRobotsStatsAndErrors) {
  SceneDetails scene;
  scene.summary.id = SceneId{3};
  scene.summary.robot = RobotId{"r\"1"};  // escaped, whatever the store holds
  scene.summary.image_size = cv::Size(768, 512);
  scene.objects.push_back(ObjectSummary{2, cv::Rect(10, 20, 30, 40), 1200.0, 0.8, 17, true, LandmarkId{SceneId{1}, 4}});
  scene.thumbnail_jpeg = {0xFF, 0xD8, 0xFF};
  const Struct s = Parse(SceneJson(scene, {SampleLoop()}));
  EXPECT_EQ(At(s, "robot_id").string_value(), "r\"1");
  EXPECT_EQ(At(s, "width").number_value(), 768);
  EXPECT_TRUE(At(s, "has_thumbnail").bool_value());
  const Struct& object = At(s, "objects").list_value().values(0).struct_value();
  EXPECT_EQ(At(At(object, "box").struct_value(), "height").number_value(), 40);
  EXPECT_TRUE(At(object, "index_object").bool_value());
  EXPECT_EQ(At(object, "landmark_scene_id").number_value(), 1);
  EXPECT_EQ(At(object, "landmark_object").number_value(), 4);
  EXPECT_EQ(At(s, "loops").list_value().values_size(), 1);

  const Struct robots = Parse(RobotsJson({RobotSummary{RobotId{"r1"}, 30, 290.0, 9}}));
  const Struct& robot = At(robots, "robots").list_value().values(0).struct_value();
  EXPECT_EQ(At(robot, "frames").number_value(), 30);
  EXPECT_EQ(At(robot, "last_capture_time_us").number_value(), 290000000);
  EXPECT_EQ(At(robot, "loops").number_value(), 9);

  ServerStats stats;
  stats.counts.scenes = 30;
  stats.counts.file_bytes = 1000;
  stats.counts.wal_bytes = 20;
  stats.index.memory_bytes = 123456;
  stats.frames_in_flight = 2;
  const Struct st = Parse(StatsJson(stats));
  EXPECT_EQ(At(st, "scenes").number_value(), 30);
  EXPECT_EQ(At(st, "database_bytes").number_value(), 1020);
  EXPECT_EQ(At(st, "index_memory_bytes").number_value(), 123456);
  EXPECT_EQ(At(st, "frames_in_flight").number_value(), 2);

  const Struct error = Parse(ErrorJson(NotFoundError(std::string(1000, 'x'))));
  const Struct& e = At(error, "error").struct_value();
  EXPECT_EQ(At(e, "code").string_value(), "NOT_FOUND");
  EXPECT_EQ(At(e, "message").string_value().size(), 300u);
  EXPECT_EQ(HttpStatusOf(StatusCode::kInvalidArgument), 400);
  EXPECT_EQ(HttpStatusOf(StatusCode::kUnauthenticated), 401);
  EXPECT_EQ(HttpStatusOf(StatusCode::kPermissionDenied), 403);
  EXPECT_EQ(HttpStatusOf(StatusCode::kNotFound), 404);
  EXPECT_EQ(HttpStatusOf(StatusCode::kInternal), 500);
}

}  // namespace
}  // namespace placerec::server
