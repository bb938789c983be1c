// Headless Chromium for tests that look at a page as a person would,
// driven over the DevTools protocol on a pipe (--remote-debugging-pipe:
// the browser reads commands on its fd 3 and writes answers and events on
// its fd 4, each message one JSON object ended by a NUL byte). No network
// port, no WebSocket, nothing but Debian's chromium.
//
//   std::optional<std::string> chromium = FindChromium();   // nullopt: skip the test
//   CdpBrowser browser;
//   ASSERT_TRUE(browser.Start(*chromium, dir).ok());
//   ASSERT_TRUE(browser.Navigate("http://127.0.0.1:PORT/").ok());
//   EXPECT_TRUE(browser.WaitFor("document.querySelectorAll('.loop').length == 3", 20s));
//   Result<Value> title = browser.Evaluate("document.title");
//   browser.Screenshot("page.png");
//
// Thread-compatible. The browser runs with a fresh profile in `dir` and is
// closed (then killed if it lingers) by the destructor.
#pragma once

#include <sys/types.h>

#include <chrono>
#include <filesystem>
#include <optional>
#include <string>

#include <google/protobuf/struct.pb.h>

#include "core/status.h"

namespace placerec::testing {

using google::protobuf::Struct;
using google::protobuf::Value;

// $PLACEREC_CHROMIUM, else /usr/bin/chromium, when it is an executable file.
std::optional<std::string> FindChromium();

class CdpBrowser {
 public:
  CdpBrowser() = default;
  ~CdpBrowser();
  CdpBrowser(const CdpBrowser&) = delete;
  CdpBrowser& operator=(const CdpBrowser&) = delete;

  // Starts the browser with a window of width x height and opens one page (tab).
  Status Start(const std::string& chromium, const std::filesystem::path& dir, int width = 1366, int height = 900);

  // Opens another tab and makes it the one the calls below act on (its
  // sessionStorage is its own).
  Status OpenPage();

  // Loads url in the current tab and waits (up to `timeout`) for its load event.
  Status Navigate(const std::string& url, std::chrono::milliseconds timeout = std::chrono::seconds(20));

  // Runs a JavaScript expression in the page (a promise is awaited) and
  // returns its value; an exception thrown is an Internal error with its text.
  Result<Value> Evaluate(const std::string& expression);

  // Evaluates `expression` every 100 ms until it is true or `timeout` passes.
  bool WaitFor(const std::string& expression, std::chrono::milliseconds timeout);

  // The current tab's viewport as a PNG file.
  Status Screenshot(const std::filesystem::path& png);

  // The browser's own stderr so far (for failure messages).
  std::string log() const;

 private:
  // Sends one command (to the current tab unless `browser_level`) and waits
  // for its answer's "result".
  Result<Struct> Call(const std::string& method, const Struct& params, bool browser_level = false,
                      std::chrono::milliseconds timeout = std::chrono::seconds(30));
  Result<std::string> ReadMessage(std::chrono::steady_clock::time_point deadline);
  void Close();

  pid_t pid_ = -1;
  int to_browser_ = -1;    // our end of the browser's fd 3
  int from_browser_ = -1;  // our end of the browser's fd 4
  std::string pending_;    // bytes read after the last NUL
  int next_id_ = 1;
  std::string session_;    // the current tab's session id
  std::filesystem::path log_path_;
  int width_ = 0;
  int height_ = 0;
};

// Decodes standard base64 (the screenshot's data); nullopt on a bad character.
std::optional<std::string> DecodeBase64(const std::string& text);

}  // namespace placerec::testing
