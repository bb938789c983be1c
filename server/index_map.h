// One map of an index server (server/README.md "Maps"): its database files,
// the in-memory index rebuilt from them, retention, the loop feed, the frame
// processor, and the handlers' context over them.
//
//   Result<std::unique_ptr<IndexMap>> map = IndexMap::Open("a", options, extractors, metrics, authorizer);
//   maps.Add((*map)->context());
//   ...
//   (*map)->Stop(deadline);             // after the gRPC server stopped taking calls
//   Status flushed = (*map)->Flush();
//
// Thread-safe as its parts are; Open, Stop and Flush from one thread.
#pragma once

#include <memory>
#include <string>

#include "core/places/place_database.h"
#include "core/status.h"
#include "server/auth.h"
#include "server/frame_processor.h"
#include "server/loop_feed.h"
#include "server/metrics.h"
#include "server/server_options.h"
#include "server/service_context.h"
#include "storage/retention.h"
#include "storage/store.h"

namespace placerec::server {

class IndexMap {
 public:
  // Opens the map's database (MapDatabasePath of --db), checks and rebuilds
  // the index from it, and starts its frame processor describing frames
  // with `extractors`. metrics and authorizer outlive the map.
  static Result<std::unique_ptr<IndexMap>> Open(const std::string& name, const ServerOptions& options,
                                                const ExtractorFactory& extractors, Metrics& metrics,
                                                const TokenAuthorizer& authorizer);

  // Open's parts put together (Open is the way to make one).
  IndexMap(const std::string& name, const ServerOptions& options, std::string database_path,
           std::unique_ptr<Store> store, std::unique_ptr<PlaceDatabase> database, const RebuildReport& rebuilt,
           const ExtractorFactory& extractors, Metrics& metrics, const TokenAuthorizer& authorizer);

  ServiceContext& context() { return context_; }
  const std::string& database_path() const { return database_path_; }
  const RebuildReport& rebuilt() const { return rebuilt_; }

  // Ends the watchers and lets admitted frames finish until `deadline`.
  void Stop(Clock::time_point deadline);
  // Everything acknowledged on disk.
  Status Flush() { return store_->Flush(); }

 private:
  const std::string database_path_;
  const std::unique_ptr<Store> store_;
  const std::unique_ptr<PlaceDatabase> database_;
  const RebuildReport rebuilt_;
  SceneRetention retention_;
  LoopFeed feed_;
  FrameProcessor processor_;
  ServiceContext context_;
};

}  // namespace placerec::server
