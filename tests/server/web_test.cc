// The web view over HTTP against real placerec-server processes on
// 127.0.0.1: its JSON equals what the operator RPCs answer for castle-P30,
// bad input gets a short 4xx and changes nothing, the token roles are the
// operator RPCs', and the HTTP port serves TLS and mutual TLS with the gRPC
// port's certificates.
#include <httplib.h>
#include <signal.h>
#include <sys/stat.h>

#include <fstream>
#include <map>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "tests/clients/json_lines.h"
#include "tests/server/server_test_support.h"
#include "tests/server/web_test_support.h"
#include "tests/test_certificates.h"

namespace placerec::testing {
namespace {
namespace fs = std::filesystem;

constexpr char kOperatorToken[] = "operator-token-5e1a9c3f7d";
constexpr char kRobotToken[] = "robot-alpha-token-0b6d2f8e4a";
constexpr const char* kApiRoutes[] = {"/api/stats", "/api/robots", "/api/loops", "/api/scenes/1",
                                      "/api/scenes/1/thumbnail.jpg"};

fs::path WriteTokens(const fs::path& dir) {
  const fs::path path = dir / "tokens";
  std::ofstream(path) << kOperatorToken << " night-shift operator\n" << kRobotToken << " alpha robot\n";
  chmod(path.c_str(), 0600);
  return path;
}

// A 64x64 JPEG of noise: a frame any robot may send, no data files needed.
v1::SubmitImageRequest NoiseFrame(int second) {
  cv::Mat image(64, 64, CV_8UC3);
  cv::RNG random(second);
  random.fill(image, cv::RNG::UNIFORM, 0, 256);
  std::vector<std::uint8_t> bytes;
  cv::imencode(".jpg", image, bytes);
  v1::SubmitImageRequest request;
  request.set_robot_id("alpha");
  request.set_capture_time_us(second * 1'000'000LL);
  request.set_image(std::string(bytes.begin(), bytes.end()));
  return request;
}

v1::GetStatsResponse Stats(v1::PlaceRecognition::Stub& stub) {
  v1::GetStatsResponse stats;
  EXPECT_TRUE(stub.GetStats(ContextWithDeadline(10).get(), v1::GetStatsRequest(), &stats).ok());
  return stats;
}

v1::GetSceneResponse Scene(v1::PlaceRecognition::Stub& stub, long long id) {
  v1::GetSceneRequest request;
  request.set_scene_id(id);
  request.set_include_thumbnail(true);
  v1::GetSceneResponse scene;
  EXPECT_TRUE(stub.GetScene(ContextWithDeadline(10).get(), request, &scene).ok());
  return scene;
}

std::vector<v1::LoopEvent> AllLoops(v1::PlaceRecognition::Stub& stub) {
  v1::ListLoopsRequest request;
  request.set_page_size(1000);
  v1::ListLoopsResponse response;
  EXPECT_TRUE(stub.ListLoops(ContextWithDeadline(10).get(), request, &response).ok());
  return {response.loops().begin(), response.loops().end()};
}

// The answer's body as JSON, after checking its status.
Struct JsonReply(const std::string& address, const std::string& path, int status = 200) {
  const HttpReply reply = HttpGet(address, path);
  EXPECT_EQ(reply.status, status) << path << ": " << reply.error << reply.body;
  EXPECT_EQ(reply.Header("Content-Type"), "application/json") << path;
  return JsonObject(reply.body);
}

void ExpectSameLoop(const Struct& json, const v1::LoopEvent& loop) {
  EXPECT_EQ(Number(json, "loop_id"), static_cast<double>(loop.loop_id()));
  EXPECT_EQ(Number(json, "scene_id"), static_cast<double>(loop.scene_id()));
  EXPECT_EQ(Text(json, "robot_id"), loop.robot_id());
  EXPECT_EQ(Number(json, "capture_time_us"), static_cast<double>(loop.capture_time_us()));
  EXPECT_EQ(Number(json, "found_time_us"), static_cast<double>(loop.found_time_us()));
  const Struct& matched = Object(json, "matched");
  EXPECT_EQ(Number(matched, "scene_id"), static_cast<double>(loop.matched().scene_id()));
  EXPECT_DOUBLE_EQ(Number(matched, "score"), loop.matched().score());
  EXPECT_EQ(Number(matched, "inliers"), loop.matched().inliers());
  const ListValue& matches = List(matched, "matches");
  ASSERT_EQ(matches.values_size(), loop.matched().matches_size());
  for (int i = 0; i < matches.values_size(); ++i) {
    const Struct& m = matches.values(i).struct_value();
    EXPECT_EQ(Number(m, "query_object"), loop.matched().matches(i).query_object());
    EXPECT_EQ(Number(m, "matched_object"), loop.matched().matches(i).matched_object());
    EXPECT_EQ(Number(m, "correspondences"), loop.matched().matches(i).correspondences());
  }
}

std::vector<double> LoopIdsIn(const Struct& json) {
  std::vector<double> ids;
  for (const auto& v : List(json, "loops").values()) ids.push_back(Number(v.struct_value(), "loop_id"));
  return ids;
}

TEST(WebTest, JsonIsWhatTheOperatorRpcsAnswer) {
  const std::vector<SequenceFrame> frames = LoadSequence("strecha-768/castle-P30");
  if (frames.empty()) GTEST_SKIP() << "shared data absent: strecha-768/castle-P30 (set PLACEREC_DATA)";
  TempDir dir;
  WebServerProcess server(dir.path());
  ASSERT_TRUE(server.Start({"--db", (dir.path() / "p.db").string()})) << server.log();
  std::unique_ptr<v1::PlaceRecognition::Stub> stub = Connect(server.address());
  StreamRobot(*stub, frames, std::chrono::steady_clock::now(), 0.0);
  const std::string& web = server.http_address();

  const v1::GetStatsResponse stats = Stats(*stub);
  const Struct s = JsonReply(web, "/api/stats");
  EXPECT_EQ(Number(s, "scenes"), 30);
  EXPECT_EQ(Number(s, "scenes"), stats.scenes());
  EXPECT_EQ(Number(s, "objects"), stats.objects());
  EXPECT_EQ(Number(s, "loops"), stats.loops());
  EXPECT_EQ(Number(s, "robots"), 1);
  EXPECT_EQ(Number(s, "landmarks"), stats.landmarks());
  EXPECT_GT(Number(s, "index_memory_bytes"), 0);
  EXPECT_EQ(Text(s, "version"), stats.version());

  const std::vector<v1::LoopEvent> loops = AllLoops(*stub);
  ASSERT_GE(loops.size(), 2u) << "castle-P30 closes its loop on frames 0-9";
  const Struct robots = JsonReply(web, "/api/robots");
  ASSERT_EQ(List(robots, "robots").values_size(), 1);
  const Struct& r1 = List(robots, "robots").values(0).struct_value();
  EXPECT_EQ(Text(r1, "robot_id"), "r1");
  EXPECT_EQ(Number(r1, "frames"), 30);
  EXPECT_EQ(Number(r1, "last_capture_time_us"), static_cast<double>(Scene(*stub, 30).capture_time_us()));
  EXPECT_EQ(Number(r1, "loops"), static_cast<double>(loops.size()));

  // Oldest first from a cursor; newest first; paged.
  const Struct all = JsonReply(web, "/api/loops?limit=500");
  ASSERT_EQ(List(all, "loops").values_size(), static_cast<int>(loops.size()));
  for (std::size_t i = 0; i < loops.size(); ++i) ExpectSameLoop(List(all, "loops").values(i).struct_value(), loops[i]);
  const std::vector<double> newest = LoopIdsIn(JsonReply(web, "/api/loops?order=newest&limit=2"));
  EXPECT_EQ(newest, (std::vector<double>{static_cast<double>(loops.back().loop_id()),
                                         static_cast<double>(loops[loops.size() - 2].loop_id())}));
  const std::string after = std::to_string(loops[0].loop_id());
  EXPECT_EQ(LoopIdsIn(JsonReply(web, "/api/loops?after=" + after + "&limit=1")),
            std::vector<double>{static_cast<double>(loops[1].loop_id())});
  EXPECT_TRUE(LoopIdsIn(JsonReply(web, "/api/loops?after=" + std::to_string(loops.back().loop_id()))).empty());

  // A scene: GetScene's objects and thumbnail, and the loops either end of which it is.
  const long long earlier = loops[0].matched().scene_id();
  const v1::GetSceneResponse scene = Scene(*stub, earlier);
  const Struct js = JsonReply(web, "/api/scenes/" + std::to_string(earlier));
  EXPECT_EQ(Number(js, "width"), scene.width());
  EXPECT_EQ(Number(js, "height"), scene.height());
  EXPECT_TRUE(Flag(js, "has_thumbnail"));
  ASSERT_EQ(List(js, "objects").values_size(), scene.objects_size());
  for (int i = 0; i < scene.objects_size(); ++i) {
    const Struct& o = List(js, "objects").values(i).struct_value();
    EXPECT_EQ(Number(o, "index"), scene.objects(i).index());
    EXPECT_EQ(Number(Object(o, "box"), "x"), scene.objects(i).box().x());
    EXPECT_EQ(Number(Object(o, "box"), "width"), scene.objects(i).box().width());
    EXPECT_EQ(Number(o, "sift_count"), scene.objects(i).sift_count());
    EXPECT_EQ(Flag(o, "index_object"), scene.objects(i).index_object());
  }
  std::vector<double> of_scene;
  for (auto it = loops.rbegin(); it != loops.rend(); ++it) {
    if (it->scene_id() == earlier || it->matched().scene_id() == earlier) of_scene.push_back(it->loop_id());
  }
  EXPECT_EQ(LoopIdsIn(js), of_scene);
  const HttpReply thumbnail = HttpGet(web, "/api/scenes/" + std::to_string(earlier) + "/thumbnail.jpg");
  EXPECT_EQ(thumbnail.status, 200);
  EXPECT_EQ(thumbnail.Header("Content-Type"), "image/jpeg");
  EXPECT_EQ(thumbnail.body, scene.thumbnail_jpeg());

  // The page, compiled in, with the headers that keep it to this server.
  const HttpReply page = HttpGet(web, "/");
  EXPECT_EQ(page.status, 200);
  EXPECT_EQ(page.Header("Content-Type"), "text/html; charset=utf-8");
  EXPECT_NE(page.body.find("<title>placerec fleet view</title>"), std::string::npos);
  EXPECT_NE(page.Header("Content-Security-Policy").find("default-src 'none'"), std::string::npos);
  EXPECT_EQ(page.Header("X-Content-Type-Options"), "nosniff");
  const HttpReply script = HttpGet(web, "/app.js");
  EXPECT_EQ(script.status, 200);
  EXPECT_EQ(script.Header("Content-Type"), "text/javascript; charset=utf-8");
  EXPECT_EQ(HttpGet(web, "/app.css").status, 200);
  std::cout << "JSON sizes: /api/stats " << HttpGet(web, "/api/stats").body.size() << " B, /api/robots "
            << HttpGet(web, "/api/robots").body.size() << " B, /api/loops?order=newest&limit=50 ("
            << loops.size() << " loops) " << HttpGet(web, "/api/loops?order=newest&limit=50").body.size()
            << " B, /api/scenes/" << earlier << " " << HttpGet(web, "/api/scenes/" + std::to_string(earlier)).body.size()
            << " B, its thumbnail " << thumbnail.body.size() << " B; page " << page.body.size() << " + "
            << script.body.size() << " B\n";
  EXPECT_EQ(server.Terminate(), 0) << server.log();
}

// The status line the server answers bytes no HTTP client would send with.
std::string StatusLine(int port, const std::string& bytes) {
  const std::string reply = RawHttpExchange(port, bytes);
  return reply.substr(0, reply.find("\r\n"));
}

TEST(WebTest, BadInputGetsAShort4xxAndChangesNothing) {
  TempDir dir;
  WebServerProcess server(dir.path());
  ASSERT_TRUE(server.Start({"--db", (dir.path() / "p.db").string()})) << server.log();
  std::unique_ptr<v1::PlaceRecognition::Stub> stub = Connect(server.address());
  for (int second = 1; second <= 3; ++second) {
    v1::SubmitImageResponse response;
    ASSERT_TRUE(stub->SubmitImage(ContextWithDeadline(30).get(), NoiseFrame(second), &response).ok());
  }
  const v1::GetStatsResponse before = Stats(*stub);
  const std::string& web = server.http_address();

  const std::string huge_query(300, 'a');
  const std::vector<std::pair<std::string, int>> refused = {
      {"/nope", 404}, {"/api", 404}, {"/api/stats/", 404}, {"/api/loops/1", 404}, {"/index.html", 404},
      {"/web/app.js", 404}, {"/server/web/index.html", 404}, {"/api/scenes/1/objects", 404},
      {"/api/scenes/1/thumbnail.png", 404},
      // Path traversal: nothing is read from the file system, so nothing is found.
      {"/../../etc/passwd", 404}, {"/%2e%2e/%2e%2e/etc/passwd", 404}, {"/app.js/../../../etc/passwd", 404},
      {"/api/scenes/1/../../../../etc/passwd", 404}, {"//etc/passwd", 404}, {"/.%2e/.%2e/etc/passwd", 404},
      {"/api/scenes/..%2f..%2fetc%2fpasswd", 404},
      // Scene ids.
      {"/api/scenes/", 400}, {"/api/scenes/0", 400}, {"/api/scenes/-1", 400}, {"/api/scenes/abc", 400},
      {"/api/scenes/1e3", 400}, {"/api/scenes/0x10", 400}, {"/api/scenes/1234567890123456", 400},
      {"/api/scenes/99999", 404}, {"/api/scenes/99999/thumbnail.jpg", 404},
      // Query strings.
      {"/api/loops?after=abc", 400}, {"/api/loops?after=-1", 400}, {"/api/loops?limit=0", 400},
      {"/api/loops?limit=501", 400}, {"/api/loops?limit=1e2", 400}, {"/api/loops?order=sideways", 400},
      {"/api/loops?after=1&after=2", 400}, {"/api/loops?bogus=1", 400}, {"/api/loops?after=", 400},
      {"/api/loops?after=%00", 400}, {"/api/loops?%zz=1", 400}, {"/api/stats?x=1", 400}, {"/?x=1", 400},
      {"/api/loops?" + huge_query, 400}, {"/api/loops?" + std::string(9000, 'a'), 414},
  };
  for (const auto& [path, status] : refused) {
    const HttpReply reply = HttpGet(web, path);
    EXPECT_EQ(reply.status, status) << path.substr(0, 80) << ": " << reply.error << reply.body;
    EXPECT_LT(reply.body.size(), 400u) << path.substr(0, 80);
    EXPECT_EQ(reply.body.find("root:"), std::string::npos) << path;
    if (status != 414) {
      EXPECT_FALSE(Text(Object(JsonObject(reply.body), "error"), "message").empty()) << path;
    }
  }
  for (const char* method : {"POST", "PUT", "DELETE", "OPTIONS"}) {
    for (const char* path : {"/", "/api/stats", "/api/scenes/1", "/api/loops"}) {
      const HttpReply reply = HttpRequest(method, web, path);
      EXPECT_EQ(reply.status, 405) << method << " " << path;
      EXPECT_EQ(reply.Header("Allow"), "GET, HEAD");
    }
  }
  EXPECT_EQ(StatusLine(server.http_port(), "GARBAGE\r\n\r\n"), "HTTP/1.1 400 Bad Request");
  EXPECT_EQ(StatusLine(server.http_port(), "POST /api/stats HTTP/1.1\r\nHost: x\r\nContent-Length: 100000\r\n\r\n" +
                                               std::string(100000, 'x')),
            "HTTP/1.1 413 Payload Too Large");

  const v1::GetStatsResponse after = Stats(*stub);
  EXPECT_EQ(after.scenes(), before.scenes());
  EXPECT_EQ(after.objects(), before.objects());
  EXPECT_EQ(after.loops(), before.loops());
  EXPECT_EQ(after.landmarks(), before.landmarks());
  EXPECT_EQ(HttpGet(web, "/api/stats").status, 200) << "still serving";
  EXPECT_NE(server.log().find("web WebScene /api/scenes/abc from 127.0.0.1 refused"), std::string::npos);
  EXPECT_EQ(server.Terminate(), 0) << server.log();
}

TEST(WebTest, EveryDataRequestNeedsAnOperatorToken) {
  TempDir dir;
  WebServerProcess server(dir.path());
  ASSERT_TRUE(server.Start({"--db", (dir.path() / "p.db").string(), "--tokens", WriteTokens(dir.path()).string()}))
      << server.log();
  const std::string& web = server.http_address();
  for (const char* path : kApiRoutes) {
    const HttpReply none = HttpGet(web, path);
    EXPECT_EQ(none.status, 401) << path;
    EXPECT_EQ(none.Header("WWW-Authenticate"), "Bearer realm=\"placerec\"") << path;
    EXPECT_EQ(HttpGet(web, path, "not-a-known-token-0000").status, 401) << path;
    const HttpReply robot = HttpGet(web, path, kRobotToken);
    EXPECT_EQ(robot.status, 403) << path;
    EXPECT_NE(robot.body.find("the token of robot alpha may not call"), std::string::npos) << robot.body;
    EXPECT_EQ(robot.body.find(kRobotToken), std::string::npos) << "a token is never echoed";
    // The operator passes the role check; scene 1 does not exist in an empty database.
    const int expected = std::string(path).starts_with("/api/scenes/") ? 404 : 200;
    EXPECT_EQ(HttpGet(web, path, kOperatorToken).status, expected) << path;
  }
  // The page holds no data and a browser cannot send a token with the navigation that loads it.
  const HttpReply page = HttpGet(web, "/");
  EXPECT_EQ(page.status, 200);
  EXPECT_NE(page.body.find("id=\"token-form\""), std::string::npos);
  EXPECT_EQ(HttpGet(web, "/app.js").status, 200);

  httplib::Client client("http://" + web);
  EXPECT_EQ(client.Get("/api/stats", {{"Authorization", std::string("bearer ") + kOperatorToken}})->status, 200)
      << "the scheme is case-insensitive";
  EXPECT_EQ(client.Get("/api/stats", {{"Authorization", std::string("Basic ") + kOperatorToken}})->status, 401);
  EXPECT_EQ(client.Get("/api/stats", {{"Authorization", std::string("Bearer ") + kOperatorToken},
                                      {"Authorization", std::string("Bearer ") + kOperatorToken}})
                ->status,
            401)
      << "two Authorization headers";
  EXPECT_EQ(server.log().find(kOperatorToken), std::string::npos);
  EXPECT_EQ(server.log().find(kRobotToken), std::string::npos);
  EXPECT_EQ(server.Terminate(), 0) << server.log();
}

TEST(WebTest, ServesTlsAndMutualTlsWithTheGrpcCertificates) {
  signal(SIGPIPE, SIG_IGN);  // a refused handshake closes the socket under the client's write
  TempDir dir;
  TestCertificates certs;
  const std::string error = MakeTestCertificates(dir.path(), certs);
  ASSERT_TRUE(error.empty()) << error;
  {
    WebServerProcess server(dir.path());
    ASSERT_TRUE(server.Start({"--db", (dir.path() / "tls.db").string(), "--tls-cert", certs.server_cert.string(),
                              "--tls-key", certs.server_key.string()}))
        << server.log();
    EXPECT_NE(server.log().find("web view on https://127.0.0.1:"), std::string::npos);
    httplib::SSLClient tls("127.0.0.1", server.http_port());
    tls.set_ca_cert_path(certs.ca.string());
    tls.enable_server_certificate_verification(true);
    const httplib::Result stats = tls.Get("/api/stats");
    ASSERT_TRUE(stats) << httplib::to_string(stats.error());
    EXPECT_EQ(stats->status, 200);
    EXPECT_EQ(HttpGet(server.http_address(), "/api/stats").status, 0) << "plain HTTP to the TLS port";
    EXPECT_EQ(server.Terminate(), 0) << server.log();
  }
  WebServerProcess server(dir.path());
  ASSERT_TRUE(server.Start({"--db", (dir.path() / "mtls.db").string(), "--tls-cert", certs.server_cert.string(),
                            "--tls-key", certs.server_key.string(), "--tls-client-ca", certs.ca.string()}))
      << server.log();
  const auto get = [&](const fs::path& cert, const fs::path& key) {
    auto client = cert.empty() ? std::make_unique<httplib::SSLClient>("127.0.0.1", server.http_port())
                               : std::make_unique<httplib::SSLClient>("127.0.0.1", server.http_port(),
                                                                      cert.string(), key.string());
    client->set_ca_cert_path(certs.ca.string());
    client->enable_server_certificate_verification(true);
    const httplib::Result result = client->Get("/api/stats");
    return result ? result->status : 0;
  };
  EXPECT_EQ(get(certs.client_cert, certs.client_key), 200);
  EXPECT_EQ(get({}, {}), 0) << "no client certificate";
  EXPECT_EQ(get(certs.rogue_cert, certs.rogue_key), 0) << "another CA's certificate";
  EXPECT_EQ(server.Terminate(), 0) << server.log();
}

TEST(WebTest, ListensOnLoopbackAndRefusesABadOrTakenAddress) {
  TempDir dir;
  WebServerProcess first(dir.path() / "a");
  fs::create_directories(dir.path() / "a");
  ASSERT_TRUE(first.Start({"--db", (dir.path() / "a.db").string(), "--http-listen", "0"})) << first.log();
  EXPECT_TRUE(first.http_address().starts_with("127.0.0.1:")) << first.http_address();
  fs::create_directories(dir.path() / "b");
  WebServerProcess second(dir.path() / "b");
  EXPECT_FALSE(second.Start({"--db", (dir.path() / "b.db").string(), "--http-listen",
                             "127.0.0.1:" + std::to_string(first.http_port())}));
  EXPECT_NE(second.log().find("web view: cannot listen on 127.0.0.1:"), std::string::npos) << second.log();
  fs::create_directories(dir.path() / "c");
  WebServerProcess bad(dir.path() / "c");
  EXPECT_FALSE(bad.Start({"--db", (dir.path() / "c.db").string(), "--http-listen", "127.0.0.1:http"}));
  EXPECT_NE(bad.log().find("--http-listen: the port must be a number"), std::string::npos) << bad.log();
  EXPECT_EQ(first.Terminate(), 0) << first.log();
}

}  // namespace
}  // namespace placerec::testing
