// Maps, the partition of the service (server/README.md "Maps"): each map is
// a place database of its own with its own database files. An index server
// serves the maps it is started with (--maps); a proxy sends each call to
// its map's server by the x-placerec-map metadata (docker/nginx/maps.conf.template).
//
//   ServedMaps maps;
//   maps.Add(context_of_map_a);           // context.map names it
//   Result<ServiceContext*> map = maps.Authorize(*call, Rpc::kGetStats, request->map_id());
//   if (!map.ok()) ...                    // the token's refusal, or INVALID_ARGUMENT / NOT_FOUND for the map
//
// Thread-safe once every map is added (then read only).
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "core/status.h"
#include "server/auth.h"
#include "server/service_context.h"

namespace placerec::server {

inline constexpr char kDefaultMap[] = "default";
inline constexpr char kMapMetadataKey[] = "x-placerec-map";

// 1-63 characters of [a-z0-9-], the first and last a letter or digit: a DNS
// label, so a map can name a file, a container and a Kubernetes object.
Status ValidateMapName(std::string_view name);

// The database file of `map` beside --db: `default` keeps --db itself (a
// server of the one default map uses today's file), another map
// DIR/STEM-MAP.EXT (placerec.db -> placerec-a.db).
std::string MapDatabasePath(const std::string& db, const std::string& map);

// The map a call names: its x-placerec-map metadata, its request's map_id,
// or both when they agree; neither names `default`. INVALID_ARGUMENT when
// the two differ, the metadata comes twice with different values, or the
// name is not a map name.
Result<std::string> RequestedMap(const CallMetadata& metadata, std::string_view map_id);

class ServedMaps {
 public:
  // A map to serve, by context.map; the context outlives this object.
  void Add(ServiceContext& context);

  // The token check of TokenAuthorizer::Authorize (robot_id as there), then
  // the map the call names (RequestedMap): NOT_FOUND naming it and the maps
  // served when it is not one of them.
  Result<ServiceContext*> Authorize(const grpc::ServerContextBase& call, Rpc rpc, std::string_view map_id,
                                    std::string_view robot_id = {}) const;

  // The first map's context, for what every map's context shares (one
  // ServerOptions made them all): the authorizer, metrics, limits, windows.
  ServiceContext& shared() const { return *maps_.front(); }

  // "a, b": the maps served, in --maps order.
  std::string names() const;

 private:
  std::vector<ServiceContext*> maps_;  // in --maps order; a handful, so searched in order
};

}  // namespace placerec::server
