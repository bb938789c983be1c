// The web view in a real browser (Debian's headless chromium, driven over
// the DevTools protocol, tests/web/cdp_browser.h) against a real server on
// 127.0.0.1 that castle-P30 is streamed into: the robots and loops listed
// from the DOM, loops found after the page loaded appearing without a
// reload, across a server restart with none missed or doubled, the loop
// pictures loaded at the stored thumbnails' sizes, and a screenshot kept in
// build/test-artefacts/. With tokens: no token and a robot token are
// refused, an operator's opens the view and is kept for the tab only.
#include <sys/stat.h>

#include <chrono>
#include <fstream>
#include <iostream>
#include <map>
#include <set>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "tests/server/server_test_support.h"
#include "tests/server/web_test_support.h"
#include "tests/web/cdp_browser.h"

namespace placerec::testing {
namespace {
namespace fs = std::filesystem;
using std::chrono::seconds;

constexpr char kCastle[] = "strecha-768/castle-P30";
constexpr char kOperatorToken[] = "operator-token-7f3c9a1e5b";
constexpr char kRobotToken[] = "robot-r1-token-2d8e6b4a0c";
constexpr char kCardsDrawn[] = "document.querySelectorAll('#loops article.loop[data-drawn]').length";

fs::path ArtefactDir() { return ServerBinary().parent_path().parent_path() / "test-artefacts"; }

// Every stored loop id, through ListLoops.
std::set<long long> StoredLoops(v1::PlaceRecognition::Stub& stub) {
  v1::ListLoopsRequest request;
  request.set_page_size(1000);
  v1::ListLoopsResponse response;
  const grpc::Status status = stub.ListLoops(ContextWithDeadline(10).get(), request, &response);
  EXPECT_TRUE(status.ok()) << status.error_message();
  std::set<long long> ids;
  for (const v1::LoopEvent& loop : response.loops()) ids.insert(loop.loop_id());
  return ids;
}

// The stored thumbnail's width and height, decoded (GetScene with `token` when set).
std::pair<int, int> ThumbnailSize(v1::PlaceRecognition::Stub& stub, long long scene, const std::string& token) {
  v1::GetSceneRequest request;
  request.set_scene_id(scene);
  request.set_include_thumbnail(true);
  v1::GetSceneResponse response;
  std::unique_ptr<grpc::ClientContext> context = ContextWithDeadline(10);
  if (!token.empty()) context->AddMetadata("authorization", "Bearer " + token);
  const grpc::Status status = stub.GetScene(context.get(), request, &response);
  if (!status.ok() || response.thumbnail_jpeg().empty()) {
    ADD_FAILURE() << "GetScene " << scene << ": " << status.error_message();
    return {0, 0};
  }
  const std::vector<std::uint8_t> jpeg(response.thumbnail_jpeg().begin(), response.thumbnail_jpeg().end());
  const cv::Mat image = cv::imdecode(jpeg, cv::IMREAD_COLOR);
  return {image.cols, image.rows};
}

class BrowserTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const std::optional<std::string> chromium = FindChromium();
    if (!chromium) GTEST_SKIP() << "no chromium at /usr/bin/chromium (scripts/setup.sh installs Debian's)";
    chromium_ = *chromium;
    frames_ = LoadSequence(kCastle);
    if (frames_.empty()) GTEST_SKIP() << "shared data absent: " << kCastle << " (set PLACEREC_DATA)";
    // Captured in the last ten minutes, as a robot's frames would be (the
    // sequence's times start at 0), so that the page shows today's times.
    const double start = std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count() -
                         600.0;
    for (SequenceFrame& frame : frames_) frame.time += start;
  }

  // Streams frames [from, to) of the castle, one stream, and returns the loops they closed.
  std::set<long long> Stream(const std::string& address, int from, int to) {
    const std::vector<SequenceFrame> part(frames_.begin() + from, frames_.begin() + to);
    std::unique_ptr<v1::PlaceRecognition::Stub> stub = Connect(address);
    const std::vector<v1::FrameResult> results = StreamRobot(*stub, part, std::chrono::steady_clock::now(), 0.0);
    EXPECT_EQ(results.size(), part.size());
    return LoopIdsOf(results);
  }

  // Frames from `next` one at a time until one closes a loop (or none are left).
  std::set<long long> StreamUntilLoop(const std::string& address, int& next) {
    std::set<long long> loops;
    while (loops.empty() && next < static_cast<int>(frames_.size())) {
      loops = Stream(address, next, next + 1);
      ++next;
    }
    return loops;
  }

  int Count(CdpBrowser& browser, const std::string& expression) {
    const Result<Value> value = browser.Evaluate(expression);
    EXPECT_TRUE(value.ok()) << value.status().ToString();
    return value.ok() ? static_cast<int>(value->number_value()) : -1;
  }

  std::set<long long> CardIds(CdpBrowser& browser) {
    const Result<Value> value =
        browser.Evaluate("[...document.querySelectorAll('#loops article.loop')].map(c => Number(c.dataset.loopId))");
    EXPECT_TRUE(value.ok()) << value.status().ToString();
    std::set<long long> ids;
    if (!value.ok()) return ids;
    for (const Value& v : value->list_value().values()) ids.insert(static_cast<long long>(v.number_value()));
    EXPECT_EQ(ids.size(), static_cast<std::size_t>(value->list_value().values_size())) << "a loop shown twice";
    return ids;
  }

  // Every loop picture on the page is a loaded image of its stored thumbnail's size.
  void ExpectPicturesLoaded(CdpBrowser& browser, v1::PlaceRecognition::Stub& stub, int cards,
                            const std::string& token = {}) {
    const Result<Value> pictures = browser.Evaluate(
        "[...document.querySelectorAll('#loops article.loop .pair img.thumb')]"
        ".map(i => [Number(i.dataset.sceneId), i.naturalWidth, i.naturalHeight, i.complete, i.width])");
    ASSERT_TRUE(pictures.ok()) << pictures.status().ToString();
    ASSERT_EQ(pictures->list_value().values_size(), 2 * cards) << "two pictures a loop";
    std::map<long long, std::pair<int, int>> sizes;
    for (const Value& v : pictures->list_value().values()) {
      const auto& f = v.list_value().values();
      const long long scene = static_cast<long long>(f[0].number_value());
      if (!sizes.contains(scene)) sizes[scene] = ThumbnailSize(stub, scene, token);
      EXPECT_TRUE(f[3].bool_value()) << "scene " << scene << "'s picture did not load";
      EXPECT_EQ(static_cast<int>(f[1].number_value()), sizes[scene].first) << "scene " << scene;
      EXPECT_EQ(static_cast<int>(f[2].number_value()), sizes[scene].second) << "scene " << scene;
      EXPECT_GT(f[4].number_value(), 100) << "scene " << scene << "'s picture is drawn too small to see";
    }
  }

  // A fresh server on a fresh database with the castle's frames up to its first loop.
  std::set<long long> StartWithFirstLoop() {
    if (!server_.Start({"--db", db_})) {
      ADD_FAILURE() << server_.log();
      return {};
    }
    return StreamUntilLoop(server_.address(), next_);
  }

  std::string chromium_;
  std::vector<SequenceFrame> frames_;
  TempDir dir_;
  const std::string db_ = (dir_.path() / "p.db").string();
  WebServerProcess server_{dir_.path()};
  int next_ = 0;  // the castle's next frame to stream
};

TEST_F(BrowserTest, ListsRobotsAndLoopsLiveAcrossARestart) {
  // Before the page opens: the frames up to the first loop.
  const std::set<long long> before = StartWithFirstLoop();
  ASSERT_FALSE(before.empty()) << "castle-P30 closed no loop";

  CdpBrowser browser;
  ASSERT_TRUE(browser.Start(chromium_, dir_.path()).ok()) << browser.log();
  const std::string url = "http://" + server_.http_address() + "/";
  const auto opened = std::chrono::steady_clock::now();
  ASSERT_TRUE(browser.Navigate(url).ok()) << browser.log();
  ASSERT_TRUE(browser.WaitFor(std::string(kCardsDrawn) + " == " + std::to_string(before.size()), seconds(30)))
      << "cards drawn: " << Count(browser, kCardsDrawn) << " of " << before.size();
  const double drawn_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - opened).count();
  std::cout << "page load: " << Count(browser, "performance.getEntriesByType('navigation')[0].loadEventEnd")
            << " ms to the load event, " << drawn_ms << " ms until " << before.size() << " loop cards were drawn\n";
  ASSERT_TRUE(browser.Evaluate("window.placerecTestMarker = 1").ok());  // gone if the page reloads

  // The robots table and the header, from the DOM.
  const Result<Value> robots = browser.Evaluate(
      "[...document.querySelectorAll('#robots tbody tr[data-robot-id]')].map(r => [...r.cells].map(c => c.textContent))");
  ASSERT_TRUE(robots.ok()) << robots.status().ToString();
  ASSERT_EQ(robots->list_value().values_size(), 1);
  const auto& row = robots->list_value().values(0).list_value().values();
  EXPECT_EQ(row[0].string_value(), "r1");
  EXPECT_EQ(row[1].string_value(), std::to_string(next_));  // frames stored
  EXPECT_EQ(row[3].string_value(), std::to_string(before.size()));
  EXPECT_TRUE(browser.WaitFor("document.getElementById('stat-loops').textContent == '" +
                                  std::to_string(before.size()) + "'", seconds(10)));
  EXPECT_TRUE(browser.WaitFor("document.getElementById('stat-robots').textContent == '1'", seconds(10)));
  EXPECT_EQ(CardIds(browser), before);
  std::unique_ptr<v1::PlaceRecognition::Stub> stub = Connect(server_.address());
  ExpectPicturesLoaded(browser, *stub, static_cast<int>(before.size()));

  // A loop found after the page loaded appears without a reload.
  std::set<long long> all = before;
  const std::set<long long> live = StreamUntilLoop(server_.address(), next_);
  ASSERT_FALSE(live.empty()) << "no loop after frame " << next_;
  all.insert(live.begin(), live.end());
  ASSERT_TRUE(browser.WaitFor(std::string(kCardsDrawn) + " == " + std::to_string(all.size()), seconds(15)))
      << "cards drawn: " << Count(browser, kCardsDrawn) << " of " << all.size();
  EXPECT_EQ(CardIds(browser), all);
  EXPECT_EQ(Count(browser, "window.placerecTestMarker"), 1) << "the page reloaded";

  // The server restarts on the same port; the page notices, reconnects, and
  // shows the loops found since, each once.
  const int http_port = server_.http_port();
  ASSERT_EQ(server_.Terminate(), 0) << server_.log();
  EXPECT_TRUE(browser.WaitFor("document.getElementById('connection').dataset.state == 'retrying'", seconds(10)));
  ASSERT_TRUE(server_.Start({"--db", db_, "--http-listen", "127.0.0.1:" + std::to_string(http_port)})) << server_.log();
  const std::set<long long> after = Stream(server_.address(), next_, static_cast<int>(frames_.size()));
  ASSERT_FALSE(after.empty()) << "no loop in frames " << next_ << "-" << frames_.size() - 1;
  all.insert(after.begin(), after.end());
  stub = Connect(server_.address());
  ASSERT_EQ(StoredLoops(*stub), all);
  ASSERT_TRUE(browser.WaitFor(std::string(kCardsDrawn) + " == " + std::to_string(all.size()), seconds(30)))
      << "cards drawn: " << Count(browser, kCardsDrawn) << " of " << all.size();
  EXPECT_EQ(CardIds(browser), all);
  EXPECT_EQ(Count(browser, "window.placerecTestMarker"), 1) << "the page reloaded";
  EXPECT_TRUE(browser.WaitFor("document.getElementById('connection').dataset.state == 'live'", seconds(10)));
  ExpectPicturesLoaded(browser, *stub, static_cast<int>(all.size()));

  // The screenshot of the README: the header caught up, the new cards' highlight faded.
  EXPECT_TRUE(browser.WaitFor("document.getElementById('stat-loops').textContent == '" + std::to_string(all.size()) +
                                  "' && document.querySelectorAll('#loops .loop.new').length == 0",
                              seconds(10)));
  ASSERT_TRUE(browser.Evaluate("window.scrollTo(0, 0)").ok());
  const fs::path screenshot = ArtefactDir() / "web-view.png";
  ASSERT_TRUE(browser.Screenshot(screenshot).ok());
  std::cout << "screenshot: " << screenshot.string() << "\n";

  // A click on a picture opens its scene: thumbnail, objects, loops.
  ASSERT_TRUE(browser.Evaluate("document.querySelector('#loops article.loop .pair img.thumb').click()").ok());
  ASSERT_TRUE(browser.WaitFor("!document.getElementById('scene-view').hidden && "
                              "document.querySelectorAll('#scene-objects tbody tr').length > 0 && "
                              "document.querySelectorAll('#scene-loops article.loop[data-drawn]').length > 0",
                              seconds(15)));
  const fs::path scene_shot = ArtefactDir() / "web-view-scene.png";
  ASSERT_TRUE(browser.Screenshot(scene_shot).ok());
  std::cout << "screenshot: " << scene_shot.string() << "\n";
  EXPECT_EQ(server_.Terminate(), 0) << server_.log();
}

TEST_F(BrowserTest, WithTokensOnlyAnOperatorSeesIt) {
  // The frames go in without tokens; the view is then opened on a server with them.
  const std::set<long long> loops = StartWithFirstLoop();
  ASSERT_FALSE(loops.empty()) << "castle-P30 closed no loop";
  ASSERT_EQ(server_.Terminate(), 0) << server_.log();
  const fs::path tokens = dir_.path() / "tokens";
  {
    std::ofstream out(tokens);
    out << kOperatorToken << " night-shift operator\n" << kRobotToken << " r1 robot\n";
  }
  chmod(tokens.c_str(), 0600);
  ASSERT_TRUE(server_.Start({"--db", db_, "--tokens", tokens.string()})) << server_.log();

  CdpBrowser browser;
  ASSERT_TRUE(browser.Start(chromium_, dir_.path()).ok()) << browser.log();
  const std::string url = "http://" + server_.http_address() + "/";
  ASSERT_TRUE(browser.Navigate(url).ok());
  const std::string asks = "!document.getElementById('token-form').hidden && "
                           "getComputedStyle(document.getElementById('view')).display == 'none' && "
                           "document.getElementById('connection').dataset.state == 'locked'";
  ASSERT_TRUE(browser.WaitFor(asks, seconds(10))) << "no token: the page should ask for one";
  EXPECT_EQ(Count(browser, "document.querySelectorAll('#loops article.loop').length"), 0);
  ASSERT_TRUE(browser.Screenshot(ArtefactDir() / "web-view-token.png").ok());

  const auto submit = [&](const std::string& token) {
    ASSERT_TRUE(browser.Evaluate("document.getElementById('token').value = '" + token +
                                 "'; document.querySelector('#token-form button').click()")
                    .ok());
  };
  submit(kRobotToken);
  ASSERT_TRUE(browser.WaitFor(asks + " && document.getElementById('token-error').textContent.includes('not an "
                                     "operator')",
                              seconds(10)))
      << "a robot token: refused and asked again";
  EXPECT_EQ(Count(browser, kCardsDrawn), 0);

  submit(kOperatorToken);
  ASSERT_TRUE(browser.WaitFor(std::string(kCardsDrawn) + " == " + std::to_string(loops.size()), seconds(30)))
      << "cards drawn: " << Count(browser, kCardsDrawn) << " of " << loops.size();
  EXPECT_EQ(CardIds(browser), loops);
  std::unique_ptr<v1::PlaceRecognition::Stub> stub = Connect(server_.address());
  ExpectPicturesLoaded(browser, *stub, static_cast<int>(loops.size()), kOperatorToken);

  // Kept for the tab: a reload does not ask again; another tab does.
  ASSERT_TRUE(browser.Navigate(url).ok());
  EXPECT_TRUE(browser.WaitFor(std::string(kCardsDrawn) + " == " + std::to_string(loops.size()), seconds(30)));
  ASSERT_TRUE(browser.OpenPage().ok());
  ASSERT_TRUE(browser.Navigate(url).ok());
  EXPECT_TRUE(browser.WaitFor(asks, seconds(10))) << "a new tab should ask for the token again";
  EXPECT_EQ(server_.Terminate(), 0) << server_.log();
}

}  // namespace
}  // namespace placerec::testing
