// placerec-server: the long-running service. Opens and checks the database,
// rebuilds the in-memory index from it, serves placerec.v1 with the health
// service (and reflection on request) and the Prometheus metrics, and on
// SIGTERM/SIGINT drains, flushes and exits 0.
#include <signal.h>

#include <cstdio>

#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/grpcpp.h>
#include <opencv2/core.hpp>
#include <spdlog/cfg/env.h>
#include <spdlog/spdlog.h>

#include "core/opencv_threads.h"
#include "server/auth.h"
#include "server/connection_limits.h"
#include "server/credentials.h"
#include "server/extractor_server.h"
#include "server/index_map.h"
#include "server/maps.h"
#include "server/serving.h"
#include "server/server_options.h"
#include "server/service.h"
#include "server/web_server.h"

namespace placerec::server {
namespace {

constexpr int kExitOk = 0;
constexpr int kExitFailure = 1;
constexpr int kExitUsage = 2;
constexpr char kServiceName[] = "placerec.v1.PlaceRecognition";

void SetUpLogging(const ServerOptions& options) {
  spdlog::set_level(spdlog::level::from_str(options.log_level));
  spdlog::cfg::load_env_levels();  // SPDLOG_LEVEL wins over --log-level
}

// Where the frames' descriptions come from: this process's pipelines, or
// the extractor pool of --extractors.
Result<ExtractorFactory> MakeExtractors(const ServerOptions& options) {
  if (options.extractors.target.empty()) return PipelineExtractors(options.pipeline);
  const DescriptionLimits limits{options.pipeline.max_analysis_side, options.pipeline.max_analysis_pixels, nullptr};
  return RemoteExtractors(options.extractors, limits, options.max_message_bytes);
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

// Every map of --maps opened, checked and rebuilt, in order; the first that
// fails ends the start-up.
Result<std::vector<std::unique_ptr<IndexMap>>> OpenMaps(const ServerOptions& options,
                                                        const ExtractorFactory& extractors, Metrics& metrics,
                                                        const TokenAuthorizer& authorizer) {
  std::vector<std::unique_ptr<IndexMap>> maps;
  for (const std::string& name : options.maps) {
    Result<std::unique_ptr<IndexMap>> map = IndexMap::Open(name, options, extractors, metrics, authorizer);
    if (!map.ok()) return map.status();
    const RebuildReport& rebuilt = (*map)->rebuilt();
    spdlog::info("map {}: database {}: {} scenes, {} objects, {} loops rebuilt in {:.2f} s", name,
                 (*map)->database_path(), rebuilt.scenes, rebuilt.objects, rebuilt.loops, rebuilt.seconds);
    maps.push_back(std::move(*map));
  }
  return maps;
}

void StopMaps(const std::vector<std::unique_ptr<IndexMap>>& maps, Clock::time_point deadline) {
  for (const std::unique_ptr<IndexMap>& map : maps) map->Stop(deadline);
}

int Serve(const ServerOptions& options) {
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
  const Result<ExtractorFactory> extractors = MakeExtractors(options);
  if (!extractors.ok()) {
    spdlog::critical("extractors: {}", extractors.status().ToString());
    return kExitFailure;
  }
  Metrics metrics;
  const Result<std::vector<std::unique_ptr<IndexMap>>> maps = OpenMaps(options, *extractors, metrics, *authorizer);
  if (!maps.ok()) {
    spdlog::critical("{}", maps.status().ToString());
    return kExitFailure;
  }
  if (!options.metrics_listen.empty()) {
    if (Status s = metrics.Serve(options.metrics_listen); !s.ok()) {
      spdlog::critical("{}", s.ToString());
      return kExitFailure;
    }
  }
  const MemoryTrimmer trimmer(std::chrono::milliseconds(static_cast<int>(options.trim_interval_s * 1000.0)));
  ServedMaps served;
  for (const std::unique_ptr<IndexMap>& map : *maps) served.Add(map->context());
  PlaceRecognitionService service(served);

  if (options.reflection) grpc::reflection::InitProtoReflectionServerBuilderPlugin();
  int port = 0;
  std::unique_ptr<grpc::Server> server = StartGrpcServer(options, *credentials, service, port);
  if (server == nullptr) {
    StopMaps(*maps, Clock::now());
    return kExitFailure;
  }
  // The web view shows the first map of --maps (server/README.md "Maps").
  Result<std::unique_ptr<WebServer>> web = StartWebView(options, served.shared());
  if (!web.ok()) {
    spdlog::critical("{}", web.status().ToString());
    server->Shutdown();
    StopMaps(*maps, Clock::now());
    return kExitFailure;
  }
  SetServing(*server, kServiceName, true);
  const std::string address = BoundAddress(options.listen, port);
  spdlog::info("placerec-server {} serving on {} ({}), metrics on port {}, maps {}; {} workers, queue depth {} a map; "
               "extraction {}",
               PLACEREC_VERSION, address, options.insecure ? "plaintext" : "TLS", metrics.bound_ports(),
               served.names(), options.worker_threads, options.queue_depth,
               options.extractors.target.empty() ? "in this process" : "on " + options.extractors.target);
  if (!options.port_file.empty()) {
    if (Status s = WritePortFile(options.port_file, address); !s.ok()) spdlog::error("{}", s.ToString());
  }

  spdlog::info("{}: shutting down (grace {:.1f} s)", WaitForStopSignal(), options.shutdown_grace_s);
  SetServing(*server, kServiceName, false);
  web->reset();
  const auto grace = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(options.shutdown_grace_s));
  StopMaps(*maps, Clock::now() + grace);
  server->Shutdown(std::chrono::system_clock::now() + std::chrono::seconds(1));
  server->Wait();
  int exit_code = kExitOk;
  for (const std::unique_ptr<IndexMap>& map : *maps) {
    if (Status s = map->Flush(); !s.ok()) {
      spdlog::error("flushing map {}'s database: {}", map->context().map, s.ToString());
      exit_code = kExitFailure;
    }
  }
  if (exit_code == kExitOk) spdlog::info("stopped cleanly");
  return exit_code;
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
  return options->role == ServerRole::kExtractor ? ServeExtractor(*options) : Serve(*options);
}
