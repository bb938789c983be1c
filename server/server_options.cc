#include "server/server_options.h"

#include <set>

#include <CLI/CLI.hpp>

#include "core/flags/database_flags.h"
#include "core/flags/pipeline_flags.h"
#include "server/maps.h"
#include "server/web_server.h"

namespace placerec::server {
namespace {

void AddNetworkFlags(CLI::App& app, ServerOptions& o) {
  app.add_option("--listen", o.listen, "gRPC address to listen on (HOST:PORT; port 0 picks one)")->capture_default_str();
  app.add_option("--port-file", o.port_file, "Write the bound HOST:PORT here once serving");
  app.add_option("--metrics-listen", o.metrics_listen, "Prometheus /metrics address; empty turns metrics off")
      ->capture_default_str();
  app.add_option("--http-listen", o.http_listen,
                 "Serve the operators' web view on HOST:PORT (a bare PORT is 127.0.0.1:PORT); off when empty");
  app.add_option("--http-port-file", o.http_port_file, "Write the web view's bound HOST:PORT here once serving");
  app.add_option("--http-threads", o.http_threads, "Web view requests served at once")->capture_default_str();
  app.add_flag("--reflection", o.reflection, "Serve gRPC server reflection");
  app.add_flag("--insecure", o.insecure, "Serve plaintext without TLS (logged as a warning)");
  app.add_option("--tls-cert", o.tls.cert_file, "Server certificate chain, PEM")->check(CLI::ExistingFile);
  app.add_option("--tls-key", o.tls.key_file, "Server private key, PEM")->check(CLI::ExistingFile);
  app.add_option("--tls-client-ca", o.tls.client_ca_file, "Require client certificates signed by this CA (mTLS)")
      ->check(CLI::ExistingFile);
  app.add_option("--tokens", o.tokens_file, "Bearer tokens: 'TOKEN NAME ROLE' per line, roles robot|operator")
      ->check(CLI::ExistingFile);
}

void AddTierFlags(CLI::App& app, ServerOptions& o) {
  app.add_option("--role", o.role,
                 "index: the index server of a map (decides and stores); extractor: a stateless placerec.v1.Extractor "
                 "that describes frames for index servers")
      ->transform(CLI::CheckedTransformer(std::map<std::string, ServerRole>{{"index", ServerRole::kIndex},
                                                                            {"extractor", ServerRole::kExtractor}},
                                          CLI::ignore_case));
  app.add_option("--extractors", o.extractors.target,
                 "Describe frames on this pool of extractors (a gRPC target: dns:///HOST:PORT, or "
                 "ipv4:ADDR:PORT,ADDR:PORT), round robin with retries; empty: in this process");
  app.add_option("--extractor-timeout", o.extractors.call_timeout_s,
                 "Seconds one frame's extraction may take on the pool, retries included")
      ->capture_default_str();
  app.add_option("--extractor-attempts", o.extractors.max_attempts,
                 "Attempts of an extraction answered UNAVAILABLE, each to the next extractor (1-5)")
      ->capture_default_str();
  app.add_option("--extractor-ca", o.extractors.ca_file, "TLS to the extractors: their certificates' CA, PEM")
      ->check(CLI::ExistingFile);
  app.add_option("--extractor-cert", o.extractors.cert_file,
                 "Mutual TLS to the extractors: this server's client certificate chain, PEM")
      ->check(CLI::ExistingFile);
  app.add_option("--extractor-key", o.extractors.key_file, "Its private key, PEM")->check(CLI::ExistingFile);
}

void AddConnectionFlags(CLI::App& app, ServerOptions& o) {
  app.add_option("--max-concurrent-streams", o.connection.max_concurrent_streams,
                 "Calls open at once on one connection (HTTP/2 SETTINGS_MAX_CONCURRENT_STREAMS)")
      ->capture_default_str();
  app.add_option("--max-connection-idle", o.connection.max_connection_idle_s,
                 "Seconds a connection without calls is kept before GOAWAY")
      ->capture_default_str();
  app.add_option("--max-connection-age", o.connection.max_connection_age_s,
                 "Seconds after which every connection gets GOAWAY (0: never; also ends long streams)")
      ->capture_default_str();
  app.add_option("--max-connection-age-grace", o.connection.max_connection_age_grace_s,
                 "Seconds the calls of an aged connection get to finish")
      ->capture_default_str();
  app.add_option("--memory-quota", o.connection.memory_quota_mb,
                 "MB of memory gRPC's transports may allocate (a grpc::ResourceQuota; 0: none)")
      ->capture_default_str();
  app.add_option("--trim-interval", o.trim_interval_s,
                 "Seconds between malloc_trim calls that give freed memory back to the system (0: never)")
      ->capture_default_str();
}

void AddCapacityFlags(CLI::App& app, ServerOptions& o) {
  app.add_option("--workers", o.worker_threads,
                 "Frames processed in parallel (with --extractors: frames sent to the pool at once)")
      ->capture_default_str();
  app.add_option("--queue-depth", o.queue_depth, "Frames admitted beyond those in workers")->capture_default_str();
  app.add_option("--decide-threads", o.decide_threads,
                 "Threads that decide, commit and apply frames in each robot's order (pipeline workers never wait "
                 "for a commit)")
      ->capture_default_str();
  app.add_option("--stream-window", o.stream_window, "Frames of one stream in flight")->capture_default_str();
  app.add_option("--max-robot-in-flight", o.max_robot_in_flight,
                 "Frames of one robot admitted and unanswered at once; more get RESOURCE_EXHAUSTED (0: no cap)")
      ->capture_default_str();
  app.add_option("--max-robot-rate", o.max_robot_rate,
                 "Frames a second one robot may submit (bursts of one second's frames); more get RESOURCE_EXHAUSTED "
                 "(0: no cap)")
      ->capture_default_str();
  app.add_option("--max-message-bytes", o.max_message_bytes, "Largest request message")->capture_default_str();
  app.add_option("--max-image-bytes", o.pipeline.limits.max_bytes, "Largest encoded image")->capture_default_str();
  app.add_option("--max-image-side", o.pipeline.limits.max_side, "Largest image width or height")
      ->capture_default_str();
  app.add_option("--max-image-pixels", o.pipeline.limits.max_pixels, "Largest width x height")->capture_default_str();
  app.add_option("--max-full-decode-pixels", o.pipeline.limits.max_full_decode_pixels,
                 "Largest width x height of a PNG or progressive JPEG, whose decode costs every pixel (a baseline "
                 "JPEG is decoded at a reduced scale)")
      ->capture_default_str();
  app.add_option("--max-future-skew", o.max_future_skew_s, "Seconds a capture time may be ahead of the server clock")
      ->capture_default_str();
  app.add_option("--watch-buffer", o.watch_buffer, "Loops a slow watcher may fall behind")->capture_default_str();
  app.add_option("--shutdown-grace", o.shutdown_grace_s, "Seconds in-flight frames get on SIGTERM")
      ->capture_default_str();
}

void AddStorageFlags(CLI::App& app, ServerOptions& o) {
  app.add_option("--db", o.store.path,
                 "SQLite database file (created when absent); of map default, another map NAME's is DIR/STEM-NAME.EXT "
                 "beside it")
      ->capture_default_str();
  app.add_option("--maps", o.maps,
                 "Maps this index server serves (comma-separated names of [a-z0-9-]); a call names its map by "
                 "x-placerec-map metadata or map_id, none for default")
      ->delimiter(',')
      ->capture_default_str();
  app.add_option("--sync", o.store.sync, "full: acknowledged frames survive power loss; normal: only a crash")
      ->transform(CLI::CheckedTransformer(std::map<std::string, SyncMode>{{"full", SyncMode::kFull},
                                                                          {"normal", SyncMode::kNormal}},
                                          CLI::ignore_case));
  app.add_flag("--integrity-check", o.store.full_integrity_check,
               "Full integrity_check at start-up instead of quick_check");
  app.add_option("--max-frames-per-commit", o.store.max_frames_per_transaction, "Group commit bound")
      ->capture_default_str();
  app.add_flag("!--no-thumbnails", o.thumbnails, "Do not keep a JPEG thumbnail per scene");
  app.add_option("--thumbnail-side", o.thumbnail.max_side, "Thumbnail longer side, pixels")->capture_default_str();
  app.add_option("--log-level", o.log_level, "trace|debug|info|warn|error|critical|off (SPDLOG_LEVEL overrides)")
      ->capture_default_str();
}

// What an extractor has no use for is refused rather than ignored.
Status ValidateExtractorRole(const ServerOptions& o) {
  if (!o.extractors.target.empty()) return InvalidArgumentError("--role extractor takes no --extractors");
  if (!o.tokens_file.empty()) {
    return InvalidArgumentError("--role extractor takes no --tokens: index servers authenticate by mutual TLS "
                                "(--tls-client-ca)");
  }
  if (!o.http_listen.empty()) return InvalidArgumentError("--role extractor has no web view (--http-listen)");
  if (o.maps != std::vector<std::string>{kDefaultMap}) return InvalidArgumentError("--role extractor serves no --maps");
  return Status::Ok();
}

// Names of maps, each once.
Status ValidateMaps(const std::vector<std::string>& maps) {
  if (maps.empty()) return InvalidArgumentError("--maps names no map");
  std::set<std::string> seen;
  for (const std::string& map : maps) {
    if (Status s = ValidateMapName(map); !s.ok()) return InvalidArgumentError("--maps: " + s.message());
    if (!seen.insert(map).second) return InvalidArgumentError("--maps names map " + map + " twice");
  }
  return Status::Ok();
}

}  // namespace

Status ServerOptions::Validate() const {
  if (listen.empty()) return InvalidArgumentError("--listen is empty");
  if (role == ServerRole::kExtractor) {
    if (Status s = ValidateExtractorRole(*this); !s.ok()) return s;
  }
  if (Status s = extractors.Validate(); !s.ok()) return s;
  if (Status s = ValidateMaps(maps); !s.ok()) return s;
  if (worker_threads < 1 || worker_threads > 256) return InvalidArgumentError("--workers must be in [1, 256]");
  if (queue_depth < 0 || queue_depth > 100000) return InvalidArgumentError("--queue-depth must be in [0, 100000]");
  if (decide_threads < 1 || decide_threads > 64) return InvalidArgumentError("--decide-threads must be in [1, 64]");
  if (stream_window < 1 || stream_window > 64) return InvalidArgumentError("--stream-window must be in [1, 64]");
  if (Status s = connection.Validate(); !s.ok()) return s;
  if (!(trim_interval_s >= 0.0 && trim_interval_s <= 86400.0)) {
    return InvalidArgumentError("--trim-interval must be in [0, 86400] seconds");
  }
  if (max_robot_in_flight < 0) return InvalidArgumentError("--max-robot-in-flight must be >= 0");
  if (!(max_robot_rate >= 0.0 && max_robot_rate <= 1e6)) {
    return InvalidArgumentError("--max-robot-rate must be in [0, 1e6] frames/s");
  }
  if (max_message_bytes < 1024 || max_message_bytes > (1LL << 31) - 1) {
    return InvalidArgumentError("--max-message-bytes must be in [1024, 2^31)");
  }
  if (static_cast<std::int64_t>(pipeline.limits.max_bytes) > max_message_bytes) {
    return InvalidArgumentError("--max-image-bytes must not exceed --max-message-bytes");
  }
  if (!(max_future_skew_s >= 0.0)) return InvalidArgumentError("--max-future-skew must be >= 0");
  if (watch_buffer < 1) return InvalidArgumentError("--watch-buffer must be >= 1");
  if (!http_listen.empty()) {
    if (Status s = ParseHttpListen(http_listen).status(); !s.ok()) return s;
  }
  if (!http_port_file.empty() && http_listen.empty()) return InvalidArgumentError("--http-port-file needs --http-listen");
  if (http_threads < 1 || http_threads > 64) return InvalidArgumentError("--http-threads must be in [1, 64]");
  if (!(shutdown_grace_s >= 0.0)) return InvalidArgumentError("--shutdown-grace must be >= 0");
  if (insecure == !tls.cert_file.empty()) {
    return InvalidArgumentError("give either --tls-cert and --tls-key, or --insecure (plaintext) explicitly");
  }
  if (tls.cert_file.empty() != tls.key_file.empty()) {
    return InvalidArgumentError("--tls-cert and --tls-key go together");
  }
  if (!tls.client_ca_file.empty() && tls.cert_file.empty()) {
    return InvalidArgumentError("--tls-client-ca needs --tls-cert and --tls-key");
  }
  if (Status s = pipeline.Validate(); !s.ok()) return s;
  if (Status s = database.Validate(); !s.ok()) return s;
  if (Status s = store.Validate(); !s.ok()) return s;
  return thumbnail.Validate();
}

Result<ServerOptions> ParseServerOptions(int argc, char** argv) {
  ServerOptions options;
  options.store.path = "placerec.db";
  CLI::App app{"placerec-server: object-based place recognition and loop closing for robot fleets"};
  app.set_config("--config", "", "Read options from this INI/TOML file (names as on the command line)");
  AddNetworkFlags(app, options);
  AddCapacityFlags(app, options);
  AddTierFlags(app, options);
  AddConnectionFlags(app, options);
  AddStorageFlags(app, options);
  cli::PipelineFlags pipeline_flags;
  cli::DatabaseFlags database_flags;
  pipeline_flags.Register(app);
  database_flags.Register(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    app.exit(e);
    return Status(StatusCode::kCancelled, "help");
  } catch (const CLI::ParseError& e) {
    return InvalidArgumentError(e.what());
  }
  if (Status s = pipeline_flags.Resolve(); !s.ok()) return s;
  if (Status s = database_flags.Resolve(); !s.ok()) return s;
  const ImageLimits limits = options.pipeline.limits;
  options.pipeline = pipeline_flags.options;
  options.pipeline.limits = limits;
  options.database = database_flags.options;
  options.extractors.insecure = options.insecure;
  if (Status s = options.Validate(); !s.ok()) return s;
  return options;
}

}  // namespace placerec::server
