#include "tests/web/cdp_browser.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <thread>
#include <vector>

#include <google/protobuf/util/json_util.h>

namespace placerec::testing {
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

constexpr int kBrowserIn = 3;   // the browser reads commands here
constexpr int kBrowserOut = 4;  // and writes answers here
constexpr auto kCloseTimeout = std::chrono::seconds(5);

std::string ToJson(const Struct& message) {
  std::string out;
  if (!google::protobuf::util::MessageToJsonString(message, &out).ok()) return "{}";
  return out;
}

Value Text(const std::string& text) {
  Value v;
  v.set_string_value(text);
  return v;
}

Value Number(double number) {
  Value v;
  v.set_number_value(number);
  return v;
}

Value Flag(bool flag) {
  Value v;
  v.set_bool_value(flag);
  return v;
}

Struct Params(std::initializer_list<std::pair<const std::string, Value>> fields) {
  Struct s;
  s.mutable_fields()->insert(fields.begin(), fields.end());
  return s;
}

const Value* Field(const Struct& s, const std::string& key) {
  const auto it = s.fields().find(key);
  return it == s.fields().end() ? nullptr : &it->second;
}

std::string TextField(const Struct& s, const std::string& key) {
  const Value* v = Field(s, key);
  return v != nullptr ? v->string_value() : std::string();
}

bool WriteAll(int fd, const std::string& bytes) {
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    done += static_cast<std::size_t>(n);
  }
  return true;
}

// Moves fd out of the way of 0-4 so that dup2 onto 3 and 4 cannot clobber it.
int Above(int fd) { return fcntl(fd, F_DUPFD, 10); }

std::vector<std::string> ChromiumArguments(const std::string& binary, const fs::path& profile, int width,
                                           int height) {
  return {binary,
          "--headless",
          "--no-sandbox",
          "--disable-gpu",
          "--disable-quic",
          "--no-first-run",
          "--no-default-browser-check",
          "--disable-background-networking",
          "--disable-component-update",
          "--disable-sync",
          "--disable-extensions",
          "--hide-scrollbars",
          "--mute-audio",
          "--remote-debugging-pipe",
          "--user-data-dir=" + profile.string(),
          "--window-size=" + std::to_string(width) + "," + std::to_string(height),
          "about:blank"};
}

}  // namespace

std::optional<std::string> FindChromium() {
  const char* configured = std::getenv("PLACEREC_CHROMIUM");
  const std::string path = configured != nullptr ? configured : "/usr/bin/chromium";
  if (access(path.c_str(), X_OK) != 0) return std::nullopt;
  return path;
}

std::optional<std::string> DecodeBase64(const std::string& text) {
  static constexpr char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  unsigned int buffer = 0;
  int bits = 0;
  for (const char c : text) {
    if (c == '=') break;
    const char* at = std::char_traits<char>::find(kAlphabet, 64, c);
    if (at == nullptr) return std::nullopt;
    buffer = (buffer << 6) | static_cast<unsigned int>(at - kAlphabet);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out.push_back(static_cast<char>((buffer >> bits) & 0xFF));
    }
  }
  return out;
}

CdpBrowser::~CdpBrowser() { Close(); }

Status CdpBrowser::Start(const std::string& chromium, const fs::path& dir, int width, int height) {
  width_ = width;
  height_ = height;
  const fs::path profile = dir / "chromium-profile";
  fs::create_directories(profile);
  log_path_ = dir / "chromium.log";
  int commands[2];  // we write [1]; the browser reads [0] as fd 3
  int answers[2];   // the browser writes [1] as fd 4; we read [0]
  if (pipe(commands) != 0 || pipe(answers) != 0) return InternalError("pipe failed");
  std::vector<std::string> args = ChromiumArguments(chromium, profile, width, height);
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_ = fork();
  if (pid_ < 0) return InternalError("fork failed");
  if (pid_ == 0) {
    setpgid(0, 0);  // its own process group: Close ends the renderers with it
    const int in = Above(commands[0]);
    const int out = Above(answers[1]);
    dup2(in, kBrowserIn);
    dup2(out, kBrowserOut);
    const int log = ::open(log_path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (log >= 0) {
      dup2(log, STDOUT_FILENO);
      dup2(log, STDERR_FILENO);
    }
    for (int fd = kBrowserOut + 1; fd < 1024; ++fd) ::close(fd);
    execv(argv[0], argv.data());
    _exit(127);
  }
  ::close(commands[0]);
  ::close(answers[1]);
  to_browser_ = commands[1];
  from_browser_ = answers[0];
  return OpenPage();
}

Status CdpBrowser::OpenPage() {
  const Result<Struct> target = Call("Target.createTarget", Params({{"url", Text("about:blank")}}), true);
  if (!target.ok()) return target.status();
  const Result<Struct> attached = Call(
      "Target.attachToTarget", Params({{"targetId", Text(TextField(*target, "targetId"))}, {"flatten", Flag(true)}}),
      true);
  if (!attached.ok()) return attached.status();
  session_ = TextField(*attached, "sessionId");
  const Result<Struct> metrics =
      Call("Emulation.setDeviceMetricsOverride", Params({{"width", Number(width_)}, {"height", Number(height_)},
                                                         {"deviceScaleFactor", Number(1)}, {"mobile", Flag(false)}}));
  return metrics.status();
}

Status CdpBrowser::Navigate(const std::string& url, std::chrono::milliseconds timeout) {
  const Result<Struct> navigated = Call("Page.navigate", Params({{"url", Text(url)}}));
  if (!navigated.ok()) return navigated.status();
  if (!TextField(*navigated, "errorText").empty()) {
    return InternalError("navigating to " + url + ": " + TextField(*navigated, "errorText"));
  }
  if (!WaitFor("document.readyState === 'complete' && location.href !== 'about:blank'", timeout)) {
    return InternalError("the page " + url + " did not finish loading");
  }
  return Status::Ok();
}

Result<Value> CdpBrowser::Evaluate(const std::string& expression) {
  const Result<Struct> answer = Call(
      "Runtime.evaluate",
      Params({{"expression", Text(expression)}, {"returnByValue", Flag(true)}, {"awaitPromise", Flag(true)}}));
  if (!answer.ok()) return answer.status();
  if (const Value* exception = Field(*answer, "exceptionDetails"); exception != nullptr) {
    return InternalError("JavaScript exception: " + ToJson(exception->struct_value()));
  }
  const Value* result = Field(*answer, "result");
  if (result == nullptr) return InternalError("Runtime.evaluate gave no result");
  const Value* value = Field(result->struct_value(), "value");
  return value != nullptr ? *value : Value();
}

bool CdpBrowser::WaitFor(const std::string& expression, std::chrono::milliseconds timeout) {
  const Clock::time_point deadline = Clock::now() + timeout;
  for (;;) {
    const Result<Value> value = Evaluate("Boolean(" + expression + ")");
    if (value.ok() && value->bool_value()) return true;
    if (Clock::now() >= deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
}

Status CdpBrowser::Screenshot(const fs::path& png) {
  const Result<Struct> shot = Call("Page.captureScreenshot", Params({{"format", Text("png")}}));
  if (!shot.ok()) return shot.status();
  const std::optional<std::string> bytes = DecodeBase64(TextField(*shot, "data"));
  if (!bytes || bytes->empty()) return InternalError("the screenshot's data is not base64");
  fs::create_directories(png.parent_path());
  std::ofstream out(png, std::ios::binary);
  out << *bytes;
  return out ? Status::Ok() : InternalError("cannot write " + png.string());
}

std::string CdpBrowser::log() const {
  std::ifstream in(log_path_);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

Result<Struct> CdpBrowser::Call(const std::string& method, const Struct& params, bool browser_level,
                                std::chrono::milliseconds timeout) {
  if (to_browser_ < 0) return InternalError("the browser is not running");
  const int id = next_id_++;
  Struct message = Params({{"id", Number(id)}, {"method", Text(method)}});
  *(*message.mutable_fields())["params"].mutable_struct_value() = params;
  if (!browser_level) (*message.mutable_fields())["sessionId"] = Text(session_);
  if (!WriteAll(to_browser_, ToJson(message) + std::string(1, '\0'))) return InternalError("the browser went away");
  const Clock::time_point deadline = Clock::now() + timeout;
  for (;;) {
    Result<std::string> text = ReadMessage(deadline);
    if (!text.ok()) return Status(text.status().code(), method + ": " + text.status().message());
    Struct answer;
    if (!google::protobuf::util::JsonStringToMessage(*text, &answer).ok()) continue;
    const Value* answer_id = Field(answer, "id");
    if (answer_id == nullptr || answer_id->number_value() != id) continue;  // an event, or another answer
    if (const Value* error = Field(answer, "error"); error != nullptr) {
      return InternalError(method + ": " + ToJson(error->struct_value()));
    }
    const Value* result = Field(answer, "result");
    return result != nullptr ? result->struct_value() : Struct();
  }
}

Result<std::string> CdpBrowser::ReadMessage(Clock::time_point deadline) {
  for (;;) {
    if (const std::size_t end = pending_.find('\0'); end != std::string::npos) {
      std::string message = pending_.substr(0, end);
      pending_.erase(0, end + 1);
      return message;
    }
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now()).count();
    if (left <= 0) return Status(StatusCode::kDeadlineExceeded, "no answer from the browser in time");
    pollfd p{from_browser_, POLLIN, 0};
    if (poll(&p, 1, static_cast<int>(left)) <= 0) continue;
    char buffer[65536];
    const ssize_t n = ::read(from_browser_, buffer, sizeof(buffer));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return InternalError("the browser closed its pipe");
    pending_.append(buffer, static_cast<std::size_t>(n));
  }
}

void CdpBrowser::Close() {
  if (pid_ <= 0) return;
  if (to_browser_ >= 0) {
    Call("Browser.close", Struct(), true, std::chrono::seconds(2)).status();
    ::close(to_browser_);
    ::close(from_browser_);
    to_browser_ = from_browser_ = -1;
  }
  const Clock::time_point deadline = Clock::now() + kCloseTimeout;
  int status = 0;
  while (waitpid(pid_, &status, WNOHANG) == 0) {
    if (Clock::now() >= deadline) {
      kill(pid_, SIGKILL);
      waitpid(pid_, &status, 0);
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  kill(-pid_, SIGKILL);  // any of its helper processes still left
  pid_ = -1;
}

}  // namespace placerec::testing
