#include "core/sequence.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <unordered_set>

namespace placerec {
namespace {

bool IsBlank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

// The whitespace-separated fields of one line.
std::vector<std::string_view> SplitFields(std::string_view line) {
  std::vector<std::string_view> fields;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && IsBlank(line[i])) ++i;
    const std::size_t start = i;
    while (i < line.size() && !IsBlank(line[i])) ++i;
    if (i > start) fields.push_back(line.substr(start, i - start));
  }
  return fields;
}

// Calls visit(line_number, fields) for every line that is neither blank nor
// a comment; stops at the first non-OK status it returns.
template <typename Visit>
Status ForEachDataLine(std::string_view text, Visit visit) {
  int line_number = 0;
  while (!text.empty()) {
    const std::size_t end = text.find('\n');
    const std::string_view line = text.substr(0, end);
    text = end == std::string_view::npos ? std::string_view() : text.substr(end + 1);
    ++line_number;
    const std::vector<std::string_view> fields = SplitFields(line);
    if (fields.empty() || fields.front().front() == '#') continue;
    if (Status s = visit(line_number, fields); !s.ok()) return s;
  }
  return Status::Ok();
}

Status LineError(int line_number, const std::string& what) {
  return InvalidArgumentError("line " + std::to_string(line_number) + ": " + what);
}

// A whole field as a non-negative int (from_chars: no locale, no exceptions,
// rejects overflow).
bool ParseIndex(std::string_view field, int& value) {
  const char* end = field.data() + field.size();
  const auto [ptr, ec] = std::from_chars(field.data(), end, value);
  return ec == std::errc() && ptr == end && value >= 0;
}

bool ParseTime(std::string_view field, double& value) {
  const char* end = field.data() + field.size();
  const auto [ptr, ec] = std::from_chars(field.data(), end, value);
  return ec == std::errc() && ptr == end;
}

// Built by appending: GCC 12's -Wrestrict misfires on "'" + std::string(...).
std::string Quoted(std::string_view field) {
  std::string quoted;
  quoted.reserve(field.size() + 2);
  quoted.append(1, '\'').append(field).append(1, '\'');
  return quoted;
}

std::string ResolvePath(std::string_view path, const std::string& base_dir) {
  const std::filesystem::path p{std::string(path)};
  if (base_dir.empty() || p.is_absolute()) return p.string();
  return (std::filesystem::path(base_dir) / p).lexically_normal().string();
}

Result<std::string> ReadWholeFile(const std::string& file) {
  // A folder opens as a stream on Linux and reads as nothing: say what it is.
  std::error_code ec;
  if (std::filesystem::is_directory(file, ec)) return NotFoundError(file + " is a folder, not a file");
  std::ifstream in(file, std::ios::binary);
  if (!in) return NotFoundError("cannot read " + file);
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) return NotFoundError("cannot read " + file);
  return text.str();
}

Status WithFileName(const std::string& file, const Status& status) {
  return Status(status.code(), file + ": " + status.message());
}

}  // namespace

Result<std::vector<SequenceFrame>> ParseSequence(std::string_view text, const std::string& base_dir) {
  std::vector<SequenceFrame> frames;
  std::unordered_set<int> seen;
  const Status status = ForEachDataLine(text, [&](int line, const std::vector<std::string_view>& f) {
    if (f.size() != 4) {
      return LineError(line, "expected 4 fields 'index path robot_id t_seconds', found " +
                                 std::to_string(f.size()));
    }
    SequenceFrame frame;
    if (!ParseIndex(f[0], frame.index)) return LineError(line, "bad frame index " + Quoted(f[0]));
    if (!ParseTime(f[3], frame.time)) return LineError(line, "bad time " + Quoted(f[3]));
    if (!std::isfinite(frame.time)) return LineError(line, "time is not finite: " + Quoted(f[3]));
    // Unreachable with whitespace splitting, but an empty robot id is what
    // the place database rejects, so say so here rather than at frame N.
    if (f[2].empty()) return LineError(line, "empty robot id");
    if (!seen.insert(frame.index).second) {
      return LineError(line, "duplicate frame index " + std::to_string(frame.index));
    }
    frame.path = ResolvePath(f[1], base_dir);
    frame.robot = RobotId{std::string(f[2])};
    frames.push_back(std::move(frame));
    return Status::Ok();
  });
  if (!status.ok()) return status;
  return frames;
}

Result<PairSet> ParsePairs(std::string_view text) {
  PairSet pairs;
  const Status status = ForEachDataLine(text, [&](int line, const std::vector<std::string_view>& f) {
    if (f.size() != 2) {
      return LineError(line, "expected 2 fields 'i j', found " + std::to_string(f.size()));
    }
    int i = 0;
    int j = 0;
    if (!ParseIndex(f[0], i)) return LineError(line, "bad frame index " + Quoted(f[0]));
    if (!ParseIndex(f[1], j)) return LineError(line, "bad frame index " + Quoted(f[1]));
    if (i == j) return LineError(line, "frame " + std::to_string(i) + " paired with itself");
    pairs.emplace(std::min(i, j), std::max(i, j));
    return Status::Ok();
  });
  if (!status.ok()) return status;
  return pairs;
}

Result<std::vector<SequenceFrame>> ReadSequence(const std::string& file) {
  Result<std::string> text = ReadWholeFile(file);
  if (!text.ok()) return text.status();
  const std::string base_dir = std::filesystem::path(file).parent_path().string();
  Result<std::vector<SequenceFrame>> frames = ParseSequence(*text, base_dir);
  if (!frames.ok()) return WithFileName(file, frames.status());
  return frames;
}

Result<PairSet> ReadPairs(const std::string& file) {
  Result<std::string> text = ReadWholeFile(file);
  if (!text.ok()) return text.status();
  Result<PairSet> pairs = ParsePairs(*text);
  if (!pairs.ok()) return WithFileName(file, pairs.status());
  return pairs;
}

}  // namespace placerec
