#include "tests/clients/cli_runner.h"

#include <fcntl.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <fstream>
#include <random>
#include <sstream>
#include <thread>

extern char** environ;

namespace placerec::testing {
namespace fs = std::filesystem;
namespace {

fs::path FreshDir(const std::string& prefix) {
  std::random_device rd;
  const fs::path dir =
      fs::temp_directory_path() / (prefix + std::to_string(getpid()) + "-" + std::to_string(rd()));
  fs::create_directories(dir);
  return dir;
}

std::string ReadWhole(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

int ExitCodeOf(int status) {
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return -1;
}

// Forks and execs `program` with stdout and stderr into dir/out and dir/err.
pid_t Spawn(const std::string& program, const std::vector<std::string>& args,
            const std::vector<std::string>& env, const fs::path& dir) {
  std::string binary = BinaryBeside(program).string();
  std::vector<std::string> arguments = args;
  std::vector<char*> argv{binary.data()};
  for (std::string& a : arguments) argv.push_back(a.data());
  argv.push_back(nullptr);
  std::vector<std::string> environment = env;
  std::vector<char*> envp;
  for (char** e = environ; *e != nullptr; ++e) envp.push_back(*e);
  for (std::string& e : environment) envp.push_back(e.data());
  envp.push_back(nullptr);
  const std::string out = (dir / "out").string(), err = (dir / "err").string();
  const pid_t pid = fork();
  if (pid == 0) {
    const int out_fd = ::open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int err_fd = ::open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (out_fd < 0 || err_fd < 0) _exit(126);
    dup2(out_fd, STDOUT_FILENO);
    dup2(err_fd, STDERR_FILENO);
    execve(binary.c_str(), argv.data(), envp.data());
    _exit(127);
  }
  return pid;
}

// Waits for pid up to `timeout`, then SIGKILLs it; the exit code.
int WaitFor(pid_t pid, std::chrono::seconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  int status = 0;
  while (std::chrono::steady_clock::now() < deadline) {
    if (waitpid(pid, &status, WNOHANG) == pid) return ExitCodeOf(status);
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  kill(pid, SIGKILL);
  waitpid(pid, &status, 0);
  return ExitCodeOf(status);
}

}  // namespace

fs::path BinaryBeside(const std::string& name) {
  return fs::read_symlink("/proc/self/exe").parent_path() / name;
}

CliResult RunCli(const std::string& program, const std::vector<std::string>& args,
                 const std::vector<std::string>& env, std::chrono::seconds timeout) {
  const ScratchDir dir;
  CliResult result;
  const pid_t pid = Spawn(program, args, env, dir.path());
  if (pid < 0) return result;
  result.exit_code = WaitFor(pid, timeout);
  result.out = ReadWhole(dir.path() / "out");
  result.err = ReadWhole(dir.path() / "err");
  return result;
}

CliProcess::CliProcess(const std::string& program, const std::vector<std::string>& args)
    : dir_(FreshDir("placerec-cli-")) {
  pid_ = Spawn(program, args, {}, dir_);
}

CliProcess::~CliProcess() {
  if (pid_ > 0) {
    kill(pid_, SIGKILL);
    int status = 0;
    waitpid(pid_, &status, 0);
  }
  std::error_code ignored;
  fs::remove_all(dir_, ignored);
}

std::string CliProcess::out() const { return ReadWhole(dir_ / "out"); }
std::string CliProcess::err() const { return ReadWhole(dir_ / "err"); }

bool CliProcess::WaitForLines(std::size_t lines, std::chrono::seconds timeout) const {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    const std::string text = out();
    if (static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n')) >= lines) return true;
    // Ended? (WNOWAIT leaves it to be reaped by Interrupt or the destructor.)
    siginfo_t info = {};
    if (pid_ <= 0 || (waitid(P_PID, static_cast<id_t>(pid_), &info, WEXITED | WNOHANG | WNOWAIT) == 0 &&
                      info.si_pid == pid_)) {
      return false;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return false;
}

int CliProcess::Interrupt(std::chrono::seconds timeout) {
  if (pid_ <= 0) return -1;
  kill(pid_, SIGINT);
  const int code = WaitFor(pid_, timeout);
  pid_ = -1;
  return code;
}

ScratchDir::ScratchDir() : path_(FreshDir("placerec-clients-")) {}

ScratchDir::~ScratchDir() {
  std::error_code ignored;
  fs::remove_all(path_, ignored);
}

}  // namespace placerec::testing
