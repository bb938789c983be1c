// A real placerec-server child process for integration tests, on
// 127.0.0.1 with a port the kernel picks and a database file of the test's.
//
//   ServerProcess server;
//   ASSERT_TRUE(server.Start({"--db", dir / "p.db"})) << server.log();
//   auto channel = grpc::CreateChannel(server.address(), grpc::InsecureChannelCredentials());
//   ...
//   EXPECT_EQ(server.Terminate(), 0);   // SIGTERM, waits, returns the exit status
//
// Start always adds --listen 127.0.0.1:0, --metrics-listen 127.0.0.1:0,
// --port-file and --insecure unless
// the arguments name their own; the server's stderr goes to a log file in a
// temporary folder (log() reads it back for failure messages).
// Thread-compatible.
#pragma once

#include <sys/types.h>

#include <chrono>
#include <cstddef>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace placerec::testing {

// The placerec-server binary beside the test binaries (build/bin/).
std::filesystem::path ServerBinary();

// A process's memory in kB from /proc/PID/status: "VmRSS" (resident now)
// or "VmHWM" (its peak resident); 0 when unreadable.
std::size_t ProcessMemoryKb(pid_t pid, const std::string& field);

// A TCP port on 127.0.0.1 where nothing listens (bound, then released).
int UnusedPort();

// Starts `binary` with `args`, its stdout and stderr appended to log_path;
// the child's pid, or -1.
pid_t SpawnLogged(const std::string& binary, std::vector<std::string> args, const std::string& log_path);

// Polls `ready` until it is true (true), the process exits (false, pid set
// to -1) or `timeout` passes (false, the process left running).
bool WaitUntilReady(pid_t& pid, std::chrono::milliseconds timeout, const std::function<bool()>& ready);

// Waits up to `timeout` for `pid` to exit, then SIGKILLs it; the exit code,
// or 128 + signal when it died by a signal.
int WaitForExit(pid_t pid, std::chrono::milliseconds timeout);

class ServerProcess {
 public:
  ServerProcess() = default;
  ~ServerProcess();  // SIGKILLs a server still running
  ServerProcess(const ServerProcess&) = delete;
  ServerProcess& operator=(const ServerProcess&) = delete;

  // Starts the server and waits (up to `timeout`) until it has written its
  // port file, i.e. it is serving. False when it exited or timed out.
  bool Start(std::vector<std::string> args,
             std::chrono::milliseconds timeout = std::chrono::seconds(60));

  // "127.0.0.1:PORT" once started.
  const std::string& address() const { return address_; }
  pid_t pid() const { return pid_; }
  bool running() const { return pid_ > 0; }

  // SIGTERM and wait (up to `timeout`, then SIGKILL); the exit code, or
  // 128 + signal when it died by a signal.
  int Terminate(std::chrono::milliseconds timeout = std::chrono::seconds(30));
  // SIGKILL and reap.
  void Kill();

  // The server's log so far.
  std::string log() const;

 private:
  int Wait(std::chrono::milliseconds timeout);

  pid_t pid_ = -1;
  std::string address_;
  std::filesystem::path dir_;   // port file and log
};

}  // namespace placerec::testing
