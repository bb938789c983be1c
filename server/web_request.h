// What the web view checks in a request before any read (server/README.md,
// "Web view"): its query parameters, each named, given at most once and
// within bounds, and the scene id in a path. Each refusal is
// InvalidArgument (HTTP 400) with a message naming the parameter.
//
//   Result<LoopFilter> filter = ParseLoopsQuery(request.params);   // /api/loops?after=12&limit=50
//
// Thread-safe (pure functions).
#pragma once

#include <map>
#include <string>
#include <string_view>

#include "core/status.h"
#include "storage/store.h"

namespace placerec::server {

// A request's decoded query parameters, as the HTTP library parses them.
using QueryParams = std::multimap<std::string, std::string>;

// Longest raw query string (after '?') accepted: the web view's longest
// real one, "after=N&limit=N&order=newest", is under 60 bytes.
inline constexpr std::size_t kMaxQueryBytes = 256;
// Most loops one /api/loops answer holds (a page shows at most 100 cards).
inline constexpr int kMaxWebLoops = 500;
// Loops listed with a scene (/api/scenes/ID), newest first.
inline constexpr int kSceneLoops = 50;
// Most robots one /api/robots answer lists.
inline constexpr int kMaxWebRobots = 1000;

// /api/loops: `after` (loop id >= 0, default 0: from the first), `limit`
// (1 to kMaxWebLoops, default 100) and `order` (`oldest`, the default:
// ascending ids after `after`, how a page follows new loops; `newest`: the
// newest `limit` of them, newest first, how a page starts).
Result<LoopFilter> ParseLoopsQuery(const QueryParams& params);

// Every other route takes no parameter.
Status ExpectNoQuery(const QueryParams& params);

// A scene id as it appears in a path: 1 to 15 decimal digits, not 0.
Result<SceneId> ParseSceneId(std::string_view text);

}  // namespace placerec::server
