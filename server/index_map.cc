#include "server/index_map.h"

#include "server/maps.h"

namespace placerec::server {
namespace {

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

}  // namespace

Result<std::unique_ptr<IndexMap>> IndexMap::Open(const std::string& name, const ServerOptions& options,
                                                 const ExtractorFactory& extractors, Metrics& metrics,
                                                 const TokenAuthorizer& authorizer) {
  SqliteStoreOptions store_options = options.store;
  store_options.path = MapDatabasePath(options.store.path, name);
  Result<std::unique_ptr<Store>> store = OpenSqliteStore(store_options);
  if (!store.ok()) {
    return Status(store.status().code(), "map " + name + ": cannot open the database " + store_options.path + ": " +
                                             store.status().message());
  }
  auto database = std::make_unique<PlaceDatabase>(options.database);
  const Result<RebuildReport> rebuilt = RebuildIndex(**store, *database);
  if (!rebuilt.ok()) {
    return Status(rebuilt.status().code(), "map " + name + ": cannot rebuild the index from " + store_options.path +
                                               ": " + rebuilt.status().message());
  }
  return std::make_unique<IndexMap>(name, options, store_options.path, std::move(*store), std::move(database),
                                    *rebuilt, extractors, metrics, authorizer);
}

// After each stored frame: its loops to the watchers, then retention's limits
// (an eviction batch, when one is due, before the robot's answer).
IndexMap::IndexMap(const std::string& name, const ServerOptions& options, std::string database_path,
                   std::unique_ptr<Store> store, std::unique_ptr<PlaceDatabase> database, const RebuildReport& rebuilt,
                   const ExtractorFactory& extractors, Metrics& metrics, const TokenAuthorizer& authorizer)
    : database_path_(std::move(database_path)),
      store_(std::move(store)),
      database_(std::move(database)),
      rebuilt_(rebuilt),
      retention_(*database_, *store_),
      processor_(ProcessorOptions(options), *database_, *store_,
                 [this](const std::vector<LoopRecord>& loops) {
                   feed_.Publish(loops);
                   (void)retention_.Enforce();  // logs its own failure; the frame is stored either way
                 },
                 extractors),
      context_{name,
               processor_,
               *database_,
               *store_,
               retention_,
               feed_,
               metrics,
               authorizer,
               RequestLimits{options.pipeline.limits, options.max_future_skew_s},
               options.stream_window,
               options.watch_buffer,
               options.max_message_bytes} {}

void IndexMap::Stop(Clock::time_point deadline) {
  feed_.Close();
  processor_.Shutdown(deadline);
}

}  // namespace placerec::server
