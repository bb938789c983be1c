// Times on the command line and in the CLI's output. The wire carries
// microseconds since the Unix epoch; people type either seconds since the
// epoch or ISO-8601 in UTC or with an offset.
//
//   Result<std::int64_t> since = ParseTimeUs("2026-12-15T10:00:00Z");   // or "1797328800"
//   std::cout << FormatTimeUs(*since);                                  // "2026-12-15T10:00:00.000Z"
//
// Thread-safe (pure functions).
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include "core/status.h"

namespace placerec::cli {

// Accepts "1797328800", "1797328800.25", "2026-12-15T10:00:00Z",
// "2026-12-15T10:00:00.5Z", "2026-12-15T11:00:00+01:00". Anything else, a
// date that does not exist, or a time before the epoch is InvalidArgument.
Result<std::int64_t> ParseTimeUs(std::string_view text);

// ISO-8601 UTC with milliseconds; "-" for 0 (no time).
std::string FormatTimeUs(std::int64_t time_us);

// Microseconds since the epoch, now.
std::int64_t NowUs();

}  // namespace placerec::cli
