#include "server/extractor_server.h"

#include <spdlog/spdlog.h>

#include <grpcpp/grpcpp.h>

#include "server/connection_limits.h"
#include "server/credentials.h"
#include "server/extractor_service.h"
#include "server/serving.h"

namespace placerec::server {
namespace {

constexpr char kExtractorService[] = "placerec.v1.Extractor";

ExtractionPoolOptions PoolOptions(const ServerOptions& options) {
  ExtractionPoolOptions pool;
  pool.worker_threads = options.worker_threads;
  pool.queue_depth = options.queue_depth;
  pool.pipeline = options.pipeline;
  return pool;
}

}  // namespace

int ServeExtractor(const ServerOptions& options) {
  const Result<std::shared_ptr<grpc::ServerCredentials>> credentials = MakeServerCredentials(options);
  if (!credentials.ok()) {
    spdlog::critical("TLS: {}", credentials.status().ToString());
    return 1;
  }
  Metrics metrics;
  if (!options.metrics_listen.empty()) {
    if (Status s = metrics.Serve(options.metrics_listen); !s.ok()) {
      spdlog::critical("{}", s.ToString());
      return 1;
    }
  }
  const MemoryTrimmer trimmer(std::chrono::milliseconds(static_cast<int>(options.trim_interval_s * 1000.0)));
  ExtractionPool pool(PoolOptions(options));
  ExtractorService service(pool, metrics, options.pipeline.limits);
  int port = 0;
  std::unique_ptr<grpc::Server> server = StartGrpcServer(options, *credentials, service, port);
  if (server == nullptr) return 1;
  SetServing(*server, kExtractorService, true);
  const std::string address = BoundAddress(options.listen, port);
  spdlog::info("placerec-server {} extractor serving on {} ({}), metrics on port {}; {} workers, queue depth {}",
               PLACEREC_VERSION, address, options.insecure ? "plaintext" : "TLS", metrics.bound_ports(),
               options.worker_threads, options.queue_depth);
  if (!options.port_file.empty()) {
    if (Status s = WritePortFile(options.port_file, address); !s.ok()) spdlog::error("{}", s.ToString());
  }
  spdlog::info("{}: shutting down (grace {:.1f} s)", WaitForStopSignal(), options.shutdown_grace_s);
  // NOT_SERVING first: the index servers' health checks take this extractor
  // out of their rotation while its admitted frames finish.
  SetServing(*server, kExtractorService, false);
  const auto grace = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(options.shutdown_grace_s));
  pool.Shutdown(Clock::now() + grace);
  server->Shutdown(std::chrono::system_clock::now() + std::chrono::seconds(1));
  server->Wait();
  spdlog::info("stopped cleanly");
  return 0;
}

}  // namespace placerec::server
