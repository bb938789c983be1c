// Everything placerec-server can be told, from the command line or a config
// file (INI/TOML, the same names without the leading dashes).
//
//   Result<ServerOptions> options = ParseServerOptions(argc, argv);
//
// Thread-compatible value type.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/image_decode.h"
#include "core/places/place_database.h"
#include "core/segmentation/pipeline.h"
#include "core/status.h"
#include "core/thumbnail.h"
#include "server/connection_limits.h"
#include "server/remote_extractor.h"
#include "storage/store.h"

namespace placerec::server {

struct TlsOptions {
  std::string cert_file;       // server certificate chain (PEM); TLS when set
  std::string key_file;        // its private key (PEM)
  std::string client_ca_file;  // mutual TLS: client certificates must be signed by this CA
};

// What this process is (server/README.md "Two tiers"): the index server of a
// map (the default, extraction in-process or by a pool with --extractors),
// or a stateless extractor serving placerec.v1.Extractor to index servers.
enum class ServerRole { kIndex, kExtractor };

struct ServerOptions {
  ServerRole role = ServerRole::kIndex;     // --role index|extractor
  std::string listen = "127.0.0.1:50051";   // gRPC address; loopback by default
  std::string port_file;                    // when set: "HOST:PORT\n" written there once serving (tests use port 0)
  std::string metrics_listen = "127.0.0.1:9464";  // Prometheus /metrics; empty turns it off
  std::string http_listen;                  // the operators' web view (HOST:PORT, or PORT for 127.0.0.1); empty: off
  std::string http_port_file;               // when set: the web view's "HOST:PORT\n" written there once serving
  int http_threads = 8;                     // web requests served at once: a page keeps 1-2 busy, a burst of pictures 6
  bool reflection = false;                  // gRPC server reflection (grpcurl, grpc_cli)
  bool insecure = false;                    // plaintext without TLS; must be asked for explicitly
  TlsOptions tls;
  std::string tokens_file;                  // "TOKEN NAME ROLE" lines; no file: no per-call authentication
  int worker_threads = 2;                   // frames extracted in parallel: one per core on the 2-core target (with --extractors: calls to the pool at once)
  int queue_depth = 8;                      // frames admitted beyond the ones in workers; more get RESOURCE_EXHAUSTED
  int decide_threads = 2;                   // threads deciding and committing frames, so pipeline workers never wait on fsync
  int stream_window = 2;                    // frames of one stream in flight at once (flow control)
  ConnectionLimits connection;              // per connection: streams, idle time, age (gRPC channel arguments)
  double trim_interval_s = 5.0;             // malloc_trim(0) this often, giving a burst's freed memory back; 0: never
  int max_robot_in_flight = 4;              // frames of one robot admitted at once (FrameProcessorOptions); 0: no cap
  double max_robot_rate = 0.0;              // frames/s of one robot (FrameProcessorOptions); 0: no cap
  std::int64_t max_message_bytes = 20 << 20;  // largest gRPC message accepted (an image plus a little)
  double max_future_skew_s = 86400.0;       // capture times further ahead of the server clock are refused
  int watch_buffer = 1024;                  // loops a slow WatchLoops client may fall behind before it is ended
  double shutdown_grace_s = 10.0;           // SIGTERM: in-flight frames get this long to finish
  std::string log_level = "info";           // spdlog level; SPDLOG_LEVEL in the environment overrides it
  PipelineOptions pipeline;                 // the core pipeline (limits are the image limits)
  PlaceDatabaseOptions database;            // the place database
  SqliteStoreOptions store;                 // the SQLite mirror; store.path is --db
  std::vector<std::string> maps{"default"}; // the maps served, each its own files beside --db (server/maps.h)
  ExtractorPoolOptions extractors;          // --extractors: the pool that describes frames; empty target: in-process
  bool thumbnails = true;                   // keep a small JPEG per scene for operators
  ThumbnailOptions thumbnail;

  Status Validate() const;
};

// Parses argv (and --config FILE). On --help, prints the help and returns
// a Status with code kCancelled (exit 0); on a bad option, InvalidArgument
// with CLI11's message (exit 2).
Result<ServerOptions> ParseServerOptions(int argc, char** argv);

}  // namespace placerec::server
