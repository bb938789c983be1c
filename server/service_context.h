// What the RPC handlers of one map share: its core, store and loop feed,
// and the metrics and request limits every map of the server shares. Owned
// by the map's IndexMap (server/index_map.h); outlives the gRPC server.
#pragma once

#include <chrono>
#include <string>

#include "core/places/place_database.h"
#include "server/auth.h"
#include "server/frame_processor.h"
#include "server/loop_feed.h"
#include "server/metrics.h"
#include "server/validation.h"
#include "storage/retention.h"
#include "storage/store.h"

namespace placerec::server {

struct ServiceContext {
  std::string map;  // the map's name (server/maps.h)
  FrameProcessor& processor;
  PlaceDatabase& database;
  Store& store;
  SceneRetention& retention;  // retention's limits and operators' forgets
  LoopFeed& feed;
  Metrics& metrics;
  const TokenAuthorizer& authorizer;  // who may call what; off without --tokens
  RequestLimits limits;
  int stream_window = 2;   // frames of one stream in flight
  int watch_buffer = 1024; // loops a watcher may fall behind
  std::int64_t max_message_bytes = 0;
  std::chrono::steady_clock::time_point started = std::chrono::steady_clock::now();
};

// Seconds since the Unix epoch, now.
double WallSeconds();
std::int64_t WallMicros();

// A gRPC deadline as a steady-clock one (max when the caller set none).
Clock::time_point SteadyDeadline(std::chrono::system_clock::time_point deadline);

}  // namespace placerec::server
