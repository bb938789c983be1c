// Debian's nginx as a child process of an integration test: a config made
// from one of docker/nginx/'s templates in a fresh folder, listening on a
// loopback port the kernel picked, stopped with the object.
//
//   NginxProcess nginx;
//   WriteFile(nginx.dir() / "routes.conf", ...);     // files the template includes
//   ASSERT_TRUE(nginx.Start(SourceDir() / "docker/nginx/maps.conf.template",
//                           {{"@ROUTES@", (nginx.dir() / "routes.conf").string()}})) << nginx.log();
//   auto channel = grpc::CreateChannel(nginx.address(), grpc::InsecureChannelCredentials());
//
// Thread-compatible.
#pragma once

#include <sys/types.h>

#include <chrono>
#include <filesystem>
#include <map>
#include <string>

namespace placerec::testing {

// /usr/sbin/nginx (scripts/setup.sh installs it).
std::filesystem::path NginxBinary();

class NginxProcess {
 public:
  NginxProcess();   // makes its folder
  ~NginxProcess();  // Stop(), then removes the folder
  NginxProcess(const NginxProcess&) = delete;
  NginxProcess& operator=(const NginxProcess&) = delete;

  // The config is the template with @PREFIX@ replaced by dir(), @LISTEN@ by
  // 127.0.0.1:PORT and each key of `substitutions` by its value. Starts
  // nginx in the foreground and waits until it accepts connections; false
  // when it exited or did not listen within `timeout` (log() says why).
  bool Start(const std::filesystem::path& config_template, const std::map<std::string, std::string>& substitutions,
             std::chrono::milliseconds timeout = std::chrono::seconds(20));

  const std::filesystem::path& dir() const { return dir_; }
  // "127.0.0.1:PORT" once started.
  const std::string& address() const { return address_; }

  // SIGQUIT (finish the open requests), waits up to 10 s, then SIGKILL; the
  // exit code, or -1 when it was not running.
  int Stop();

  // nginx's error log and its own stderr.
  std::string log() const;

 private:
  pid_t pid_ = -1;
  std::string address_;
  std::filesystem::path dir_;
};

}  // namespace placerec::testing
