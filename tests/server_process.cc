#include "tests/server_process.h"

#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <fstream>
#include <random>
#include <sstream>
#include <thread>

namespace placerec::testing {

int UnusedPort() {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in address = {};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  address.sin_port = 0;
  socklen_t length = sizeof address;
  bind(fd, reinterpret_cast<sockaddr*>(&address), sizeof address);
  getsockname(fd, reinterpret_cast<sockaddr*>(&address), &length);
  close(fd);
  return ntohs(address.sin_port);
}

namespace fs = std::filesystem;

namespace {

bool HasFlag(const std::vector<std::string>& args, const std::string& flag) {
  return std::find(args.begin(), args.end(), flag) != args.end();
}

fs::path FreshTempDir() {
  std::random_device rd;
  const fs::path dir = fs::temp_directory_path() / ("placerec-server-" + std::to_string(getpid()) + "-" +
                                                    std::to_string(rd()));
  fs::create_directories(dir);
  return dir;
}

std::string ReadWholeFile(const fs::path& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

int ExitCodeOf(int status) {
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return -1;
}

}  // namespace

std::size_t ProcessMemoryKb(pid_t pid, const std::string& field) {
  std::ifstream status("/proc/" + std::to_string(pid) + "/status");
  std::string key;
  while (status >> key) {
    if (key == field + ":") {
      std::size_t kb = 0;
      status >> kb;
      return kb;
    }
  }
  return 0;
}

pid_t SpawnLogged(const std::string& binary, std::vector<std::string> args, const std::string& log_path) {
  std::string program = binary;
  std::vector<char*> argv;
  argv.push_back(program.data());
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  const pid_t pid = fork();
  if (pid != 0) return pid;
  const int fd = ::open(log_path.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
  if (fd >= 0) {
    dup2(fd, STDERR_FILENO);
    dup2(fd, STDOUT_FILENO);
  }
  execv(program.c_str(), argv.data());
  _exit(127);
}

bool WaitUntilReady(pid_t& pid, std::chrono::milliseconds timeout, const std::function<bool()>& ready) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    int status = 0;
    if (waitpid(pid, &status, WNOHANG) == pid) {
      pid = -1;
      return false;
    }
    if (ready()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return false;
}

int WaitForExit(pid_t pid, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    int status = 0;
    if (waitpid(pid, &status, WNOHANG) == pid) return ExitCodeOf(status);
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  kill(pid, SIGKILL);
  int status = 0;
  waitpid(pid, &status, 0);
  return ExitCodeOf(status);
}

fs::path ServerBinary() {
  const fs::path self = fs::read_symlink("/proc/self/exe");
  return self.parent_path() / "placerec-server";
}

ServerProcess::~ServerProcess() {
  Kill();
  std::error_code ignored;
  if (!dir_.empty()) fs::remove_all(dir_, ignored);
}

bool ServerProcess::Start(std::vector<std::string> args, std::chrono::milliseconds timeout) {
  if (dir_.empty()) dir_ = FreshTempDir();
  const fs::path port_file = dir_ / "port";
  fs::remove(port_file);
  if (!HasFlag(args, "--listen")) args.insert(args.end(), {"--listen", "127.0.0.1:0"});
  if (!HasFlag(args, "--metrics-listen")) args.insert(args.end(), {"--metrics-listen", "127.0.0.1:0"});
  if (!HasFlag(args, "--insecure") && !HasFlag(args, "--tls-cert")) args.push_back("--insecure");
  args.insert(args.end(), {"--port-file", port_file.string()});
  pid_ = SpawnLogged(ServerBinary().string(), std::move(args), (dir_ / "server.log").string());
  if (pid_ < 0) return false;
  const bool ready = WaitUntilReady(pid_, timeout, [&] {
    const std::string port = ReadWholeFile(port_file);
    if (port.empty() || port.back() != '\n') return false;
    address_ = port.substr(0, port.size() - 1);
    return true;
  });
  if (!ready) Kill();
  return ready;
}

int ServerProcess::Wait(std::chrono::milliseconds timeout) {
  const int code = WaitForExit(pid_, timeout);
  pid_ = -1;
  return code;
}

int ServerProcess::Terminate(std::chrono::milliseconds timeout) {
  if (pid_ <= 0) return -1;
  kill(pid_, SIGTERM);
  return Wait(timeout);
}

void ServerProcess::Kill() {
  if (pid_ <= 0) return;
  kill(pid_, SIGKILL);
  int status = 0;
  waitpid(pid_, &status, 0);
  pid_ = -1;
}

std::string ServerProcess::log() const { return dir_.empty() ? std::string() : ReadWholeFile(dir_ / "server.log"); }

}  // namespace placerec::testing
