#include "server/maps.h"

#include <algorithm>
#include <filesystem>

namespace placerec::server {
namespace {

constexpr std::size_t kMaxMapName = 63;

bool IsLetterOrDigit(char c) { return (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9'); }

// The x-placerec-map metadata: empty when absent; INVALID_ARGUMENT when its
// values differ.
Result<std::string> MetadataMap(const CallMetadata& metadata) {
  const auto [first, last] = metadata.equal_range(kMapMetadataKey);
  std::string name;
  for (auto it = first; it != last; ++it) {
    const std::string value(it->second.data(), it->second.size());
    if (it != first && value != name) {
      return InvalidArgumentError("the x-placerec-map metadata names two maps: " + name + " and " + value);
    }
    name = value;
  }
  return name;
}

}  // namespace

Status ValidateMapName(std::string_view name) {
  const bool valid = !name.empty() && name.size() <= kMaxMapName && IsLetterOrDigit(name.front()) &&
                     IsLetterOrDigit(name.back()) &&
                     std::all_of(name.begin(), name.end(), [](char c) { return IsLetterOrDigit(c) || c == '-'; });
  if (valid) return Status::Ok();
  return InvalidArgumentError("a map name is 1-63 characters of [a-z0-9-], starting and ending with a letter or "
                              "digit; got '" + std::string(name.substr(0, kMaxMapName + 1)) + "'");
}

std::string MapDatabasePath(const std::string& db, const std::string& map) {
  if (map == kDefaultMap) return db;
  const std::filesystem::path path(db);
  return (path.parent_path() / (path.stem().string() + "-" + map + path.extension().string())).string();
}

Result<std::string> RequestedMap(const CallMetadata& metadata, std::string_view map_id) {
  Result<std::string> from_metadata = MetadataMap(metadata);
  if (!from_metadata.ok()) return from_metadata;
  if (!from_metadata->empty() && !map_id.empty() && *from_metadata != map_id) {
    return InvalidArgumentError("the x-placerec-map metadata names map " + *from_metadata + ", the request's map_id " +
                                std::string(map_id.substr(0, kMaxMapName + 1)));
  }
  std::string name = !from_metadata->empty() ? *from_metadata : std::string(map_id);
  if (name.empty()) return std::string(kDefaultMap);
  if (Status s = ValidateMapName(name); !s.ok()) return s;
  return name;
}

void ServedMaps::Add(ServiceContext& context) { maps_.push_back(&context); }

Result<ServiceContext*> ServedMaps::Authorize(const grpc::ServerContextBase& call, Rpc rpc, std::string_view map_id,
                                              std::string_view robot_id) const {
  if (Status s = shared().authorizer.Authorize(call, rpc, robot_id); !s.ok()) return s;
  const Result<std::string> name = RequestedMap(call.client_metadata(), map_id);
  if (!name.ok()) return name.status();
  for (ServiceContext* map : maps_) {
    if (map->map == *name) return map;
  }
  return NotFoundError("map " + *name + " is not served here (this server serves " + names() + ")");
}

std::string ServedMaps::names() const {
  std::string list;
  for (const ServiceContext* map : maps_) list += (list.empty() ? "" : ", ") + map->map;
  return list;
}

}  // namespace placerec::server
