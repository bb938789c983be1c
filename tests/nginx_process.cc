#include "tests/nginx_process.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <unistd.h>

#include <fstream>
#include <random>
#include <sstream>

#include "tests/server_process.h"

namespace placerec::testing {
namespace fs = std::filesystem;
namespace {

std::string ReadText(const fs::path& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

void ReplaceAll(std::string& text, const std::string& from, const std::string& to) {
  for (std::size_t at = text.find(from); at != std::string::npos; at = text.find(from, at + to.size())) {
    text.replace(at, from.size(), to);
  }
}

bool Accepts(int port) {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in address = {};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  address.sin_port = htons(static_cast<std::uint16_t>(port));
  const bool connected = connect(fd, reinterpret_cast<sockaddr*>(&address), sizeof address) == 0;
  close(fd);
  return connected;
}

}  // namespace

fs::path NginxBinary() { return "/usr/sbin/nginx"; }

NginxProcess::NginxProcess() {
  std::random_device rd;
  dir_ = fs::temp_directory_path() / ("placerec-nginx-" + std::to_string(getpid()) + "-" + std::to_string(rd()));
  fs::create_directories(dir_);
  // Run as root, nginx's workers are `nobody`: they write its temporary files here.
  fs::permissions(dir_, fs::perms::all);
}

NginxProcess::~NginxProcess() {
  Stop();
  std::error_code ignored;
  fs::remove_all(dir_, ignored);
}

bool NginxProcess::Start(const fs::path& config_template, const std::map<std::string, std::string>& substitutions,
                         std::chrono::milliseconds timeout) {
  const int port = UnusedPort();
  std::string config = ReadText(config_template);
  if (config.empty()) return false;
  ReplaceAll(config, "@PREFIX@", dir_.string());
  ReplaceAll(config, "@LISTEN@", "127.0.0.1:" + std::to_string(port));
  for (const auto& [placeholder, value] : substitutions) ReplaceAll(config, placeholder, value);
  std::ofstream(dir_ / "nginx.conf") << config;
  pid_ = SpawnLogged(NginxBinary().string(),
                     {"-p", dir_.string(), "-c", (dir_ / "nginx.conf").string(), "-g", "daemon off;"},
                     (dir_ / "stderr").string());
  if (pid_ < 0) return false;
  if (WaitUntilReady(pid_, timeout, [port] { return Accepts(port); })) {
    address_ = "127.0.0.1:" + std::to_string(port);
    return true;
  }
  Stop();
  return false;
}

int NginxProcess::Stop() {
  if (pid_ <= 0) return -1;
  kill(pid_, SIGQUIT);
  const int code = WaitForExit(pid_, std::chrono::seconds(10));
  pid_ = -1;
  return code;
}

std::string NginxProcess::log() const { return ReadText(dir_ / "error.log") + ReadText(dir_ / "stderr"); }

}  // namespace placerec::testing
