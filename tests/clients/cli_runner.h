// The CLI binaries (build*/bin/placerec, placerec-load) run as child
// processes by the client tests, with their output captured.
//
//   CliResult r = RunCli("placerec", {"stats", "--server", server.address(), "--json"});
//   EXPECT_EQ(r.exit_code, 0) << r.err;
//
//   CliProcess follow("placerec", {"loops", "--follow", ...});   // runs in the background
//   ... follow.out() ...
//   EXPECT_EQ(follow.Interrupt(), 0);                            // SIGINT, wait, exit code
//
// Thread-compatible.
#pragma once

#include <sys/types.h>

#include <chrono>
#include <filesystem>
#include <string>
#include <vector>

#include "tests/server_process.h"  // UnusedPort

namespace placerec::testing {

// A binary beside the test binary.
std::filesystem::path BinaryBeside(const std::string& name);

struct CliResult {
  int exit_code = -1;  // 128 + signal when killed; -1 when it could not start
  std::string out;
  std::string err;
};

// Runs the program to its end (SIGKILLed after `timeout`) with `env` ("K=V")
// added to the environment.
CliResult RunCli(const std::string& program, const std::vector<std::string>& args,
                 const std::vector<std::string>& env = {},
                 std::chrono::seconds timeout = std::chrono::seconds(240));

class CliProcess {
 public:
  CliProcess(const std::string& program, const std::vector<std::string>& args);
  ~CliProcess();  // SIGKILLs it if still running
  CliProcess(const CliProcess&) = delete;
  CliProcess& operator=(const CliProcess&) = delete;

  std::string out() const;
  std::string err() const;
  // Waits (up to `timeout`) until stdout holds at least `lines` lines; false
  // when the process ended or the time ran out first.
  bool WaitForLines(std::size_t lines, std::chrono::seconds timeout = std::chrono::seconds(120)) const;
  // SIGINT and wait (SIGKILL after `timeout`); the exit code.
  int Interrupt(std::chrono::seconds timeout = std::chrono::seconds(30));

 private:
  pid_t pid_ = -1;
  std::filesystem::path dir_;
};


// A fresh temporary folder, removed with the object.
class ScratchDir {
 public:
  ScratchDir();
  ~ScratchDir();
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

}  // namespace placerec::testing
