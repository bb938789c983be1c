#include "server/web_request.h"

#include <algorithm>
#include <charconv>
#include <set>

namespace placerec::server {
namespace {

constexpr std::size_t kMaxIdDigits = 15;  // below 2^53: exact as a JSON number

// Parameter names are echoed in messages only when they are one of ours.
Status OnlyKnown(const QueryParams& params, const std::set<std::string_view>& known) {
  for (auto it = params.begin(); it != params.end(); it = params.upper_bound(it->first)) {
    if (!known.contains(it->first)) return InvalidArgumentError("unknown query parameter");
    if (params.count(it->first) > 1) return InvalidArgumentError(it->first + " is given more than once");
  }
  return Status::Ok();
}

// A decimal integer in [min, max], digits only (no sign, space or exponent).
Result<std::int64_t> ParseBounded(std::string_view name, std::string_view text, std::int64_t min, std::int64_t max) {
  const std::string range = " must be an integer in [" + std::to_string(min) + ", " + std::to_string(max) + "]";
  const bool digits = !text.empty() && text.size() <= kMaxIdDigits &&
                      std::all_of(text.begin(), text.end(), [](char c) { return c >= '0' && c <= '9'; });
  std::int64_t value = 0;
  if (!digits || std::from_chars(text.data(), text.data() + text.size(), value).ec != std::errc() || value < min ||
      value > max) {
    return InvalidArgumentError(std::string(name) + range);
  }
  return value;
}

}  // namespace

Result<LoopFilter> ParseLoopsQuery(const QueryParams& params) {
  if (Status s = OnlyKnown(params, {"after", "limit", "order"}); !s.ok()) return s;
  LoopFilter filter;
  if (const auto it = params.find("after"); it != params.end()) {
    const Result<std::int64_t> after = ParseBounded("after", it->second, 0, 999'999'999'999'999);
    if (!after.ok()) return after.status();
    filter.after_id = *after;
  }
  if (const auto it = params.find("limit"); it != params.end()) {
    const Result<std::int64_t> limit = ParseBounded("limit", it->second, 1, kMaxWebLoops);
    if (!limit.ok()) return limit.status();
    filter.limit = static_cast<int>(*limit);
  }
  if (const auto it = params.find("order"); it != params.end()) {
    if (it->second != "oldest" && it->second != "newest") return InvalidArgumentError("order must be oldest or newest");
    filter.newest_first = it->second == "newest";
  }
  return filter;
}

Status ExpectNoQuery(const QueryParams& params) {
  if (!params.empty()) return InvalidArgumentError("this page takes no query parameter");
  return Status::Ok();
}

Result<SceneId> ParseSceneId(std::string_view text) {
  const Result<std::int64_t> id = ParseBounded("scene id", text, 1, 999'999'999'999'999);
  if (!id.ok()) return id.status();
  return SceneId{*id};
}

}  // namespace placerec::server
