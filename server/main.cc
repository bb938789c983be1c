// placerec-server: the long-running service. Opens and checks the database,
// rebuilds the in-memory index from it, serves placerec.v1 with the health
// service (and reflection on request) and the Prometheus metrics, and on
// SIGTERM/SIGINT drains, flushes and exits 0.
#include <signal.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/grpcpp.h>
#include <grpcpp/health_check_service_interface.h>
#include <opencv2/core.hpp>
#include <spdlog/cfg/env.h>
#include <spdlog/spdlog.h>

#include "core/opencv_threads.h"
#include "server/auth.h"
#include "server/connection_limits.h"
#include "server/credentials.h"
#include "server/server_options.h"
#include "server/service.h"
#include "server/web_server.h"

namespace placerec::server {
namespace {

constexpr int kExitOk = 0;
constexpr int kExitFailure = 1;
constexpr int kExitUsage = 2;
constexpr char kServiceName[] = "placerec.v1.PlaceRecognition";

// SIGTERM and SIGINT are blocked in every thread and taken by sigwait in main.
sigset_t StopSignals() {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGTERM);
  sigaddset(&set, SIGINT);
  return set;
}

void SetUpLogging(const ServerOptions& options) {
  spdlog::set_level(spdlog::level::from_str(options.log_level));
  spdlog::cfg::load_env_levels();  // SPDLOG_LEVEL wins over --log-level
}

// "HOST:PORT\n", written whole (rename) so a reader never sees half of it.
Status WritePortFile(const std::string& path, const std::string& address) {
  const std::string temporary = path + ".tmp";
  {
    std::ofstream out(temporary);
    out << address << "\n";
    if (!out) return InternalError("cannot write " + temporary);
  }
  std::error_code error;
  std::filesystem::rename(temporary, path, error);
  if (error) return InternalError("cannot rename " + temporary + ": " + error.message());
  return Status::Ok();
}

std::string BoundAddress(const std::string& listen, int port) {
  const std::size_t colon = listen.rfind(':');
  return (colon == std::string::npos ? listen : listen.substr(0, colon)) + ":" + std::to_string(port);
}

FrameProcessorOptions ProcessorOptions(const ServerOptions& options) {
  FrameProcessorOptions p;
  p.worker_threads = options.worker_threads;
  p.queue_depth = options.queue_depth;
  p.decide_threads = options.decide_threads;
  p.max_robot_in_flight = options.max_robot_in_flight;
  p.max_robot_rate = options.max_robot_rate;
  p.pipeline = options.pipeline;
  p.thumbnails = options.thumbnails;
  p.thumbnail = options.thumbnail;
  return p;
}

void SetServing(grpc::Server& server, bool serving) {
  grpc::HealthCheckServiceInterface* health = server.GetHealthCheckService();
  if (health == nullptr) return;
  health->SetServingStatus(serving);
  health->SetServingStatus(kServiceName, serving);
}

// The web view when --http-listen asks for it (null when not), serving.
Result<std::unique_ptr<WebServer>> StartWebView(const ServerOptions& options, ServiceContext& context) {
  if (options.http_listen.empty()) return std::unique_ptr<WebServer>();
  Result<std::unique_ptr<WebServer>> web = WebServer::Start(options, context);
  if (!web.ok()) return web;
  spdlog::info("web view on {}", (*web)->url());
  if (!options.http_port_file.empty()) {
    if (Status s = WritePortFile(options.http_port_file, (*web)->address()); !s.ok()) spdlog::error("{}", s.ToString());
  }
  return web;
}

int Serve(const ServerOptions& options) {
  Result<std::unique_ptr<Store>> store = OpenSqliteStore(options.store);
  if (!store.ok()) {
    spdlog::critical("cannot open the database {}: {}", options.store.path, store.status().ToString());
    return kExitFailure;
  }
  PlaceDatabase database(options.database);
  const Result<RebuildReport> rebuilt = RebuildIndex(**store, database);
  if (!rebuilt.ok()) {
    spdlog::critical("cannot rebuild the index from {}: {}", options.store.path, rebuilt.status().ToString());
    return kExitFailure;
  }
  const Result<std::shared_ptr<grpc::ServerCredentials>> credentials = MakeServerCredentials(options);
  if (!credentials.ok()) {
    spdlog::critical("TLS: {}", credentials.status().ToString());
    return kExitFailure;
  }
  const Result<TokenAuthorizer> authorizer = LoadTokenAuthorizer(options.tokens_file);
  if (!authorizer.ok()) {
    spdlog::critical("{}", authorizer.status().ToString());
    return kExitFailure;
  }
  if (authorizer->enabled() && options.insecure) {
    spdlog::warn("--tokens with --insecure: the tokens cross the network in plaintext");
  }
  Metrics metrics;
  if (!options.metrics_listen.empty()) {
    if (Status s = metrics.Serve(options.metrics_listen); !s.ok()) {
      spdlog::critical("{}", s.ToString());
      return kExitFailure;
    }
  }
  const MemoryTrimmer trimmer(std::chrono::milliseconds(static_cast<int>(options.trim_interval_s * 1000.0)));
  LoopFeed feed;
  SceneRetention retention(database, **store);
  // After each stored frame: its loops to the watchers, then retention's
  // limits (an eviction batch, when one is due, before the robot's answer).
  FrameProcessor processor(ProcessorOptions(options), database, **store,
                           [&feed, &retention](const std::vector<LoopRecord>& loops) {
                             feed.Publish(loops);
                             (void)retention.Enforce();  // logs its own failure; the frame is stored either way
                           });
  ServiceContext context{processor, database, **store, retention, feed, metrics, *authorizer,
                         RequestLimits{options.pipeline.limits, options.max_future_skew_s},
                         options.stream_window, options.watch_buffer, options.max_message_bytes};
  PlaceRecognitionService service(context);

  grpc::EnableDefaultHealthCheckService(true);
  if (options.reflection) grpc::reflection::InitProtoReflectionServerBuilderPlugin();
  grpc::ServerBuilder builder;
  int port = 0;
  builder.AddListeningPort(options.listen, *credentials, &port);
  builder.SetMaxReceiveMessageSize(static_cast<int>(options.max_message_bytes));
  builder.SetMaxSendMessageSize(static_cast<int>(options.max_message_bytes));
  ApplyConnectionLimits(options.connection, builder);
  builder.RegisterService(&service);
  std::unique_ptr<grpc::Server> server = builder.BuildAndStart();
  if (server == nullptr || port == 0) {
    spdlog::critical("cannot listen on {}", options.listen);
    processor.Shutdown(Clock::now());
    return kExitFailure;
  }
  Result<std::unique_ptr<WebServer>> web = StartWebView(options, context);
  if (!web.ok()) {
    spdlog::critical("{}", web.status().ToString());
    server->Shutdown();
    processor.Shutdown(Clock::now());
    return kExitFailure;
  }
  SetServing(*server, true);
  const std::string address = BoundAddress(options.listen, port);
  spdlog::info("placerec-server {} serving on {} ({}), metrics on port {}, database {}: {} scenes, {} objects, {} loops "
               "rebuilt in {:.2f} s; {} workers, queue depth {}",
               PLACEREC_VERSION, address, options.insecure ? "plaintext" : "TLS",
               metrics.bound_ports(), options.store.path, rebuilt->scenes,
               rebuilt->objects, rebuilt->loops, rebuilt->seconds, options.worker_threads, options.queue_depth);
  if (!options.port_file.empty()) {
    if (Status s = WritePortFile(options.port_file, address); !s.ok()) spdlog::error("{}", s.ToString());
  }

  const sigset_t stop = StopSignals();
  int signal_number = 0;
  sigwait(&stop, &signal_number);
  spdlog::info("{}: shutting down (grace {:.1f} s)", signal_number == SIGTERM ? "SIGTERM" : "SIGINT",
               options.shutdown_grace_s);
  SetServing(*server, false);
  web->reset();
  feed.Close();
  const auto grace = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(options.shutdown_grace_s));
  processor.Shutdown(Clock::now() + grace);
  server->Shutdown(std::chrono::system_clock::now() + std::chrono::seconds(1));
  server->Wait();
  if (Status s = (*store)->Flush(); !s.ok()) {
    spdlog::error("flushing the database: {}", s.ToString());
    return kExitFailure;
  }
  spdlog::info("stopped cleanly");
  return kExitOk;
}

}  // namespace
}  // namespace placerec::server

int main(int argc, char** argv) {
  using namespace placerec::server;
  const sigset_t stop = StopSignals();
  pthread_sigmask(SIG_BLOCK, &stop, nullptr);  // before any thread starts
  signal(SIGPIPE, SIG_IGN);
  placerec::Result<ServerOptions> options = ParseServerOptions(argc, argv);
  if (!options.ok()) {
    if (options.status().code() == placerec::StatusCode::kCancelled) return kExitOk;  // --help
    std::fprintf(stderr, "placerec-server: %s\n", options.status().message().c_str());
    return kExitUsage;
  }
  SetUpLogging(*options);
  const placerec::Result<std::optional<int>> opencv_threads = placerec::ApplyOpenCvThreadsFromEnvironment();
  if (!opencv_threads.ok()) {
    spdlog::critical("{}", opencv_threads.status().ToString());
    return kExitUsage;
  }
  if (opencv_threads->has_value()) {
    spdlog::info("OpenCV threads set by PLACEREC_OPENCV_THREADS: {}", cv::getNumThreads());
  }
  return Serve(*options);
}
