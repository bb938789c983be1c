#include "clients/time_text.h"

#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <utility>

namespace placerec::cli {
namespace {

// 9999-12-31T23:59:59Z: beyond it ISO-8601 needs more than four year digits.
constexpr double kLastSecond = 253402300799.0;

// "'TEXT' WHY" (built by appending: GCC 12 warns falsely on "literal" + string&&).
Status TimeError(std::string_view text, std::string_view why) {
  std::string message = "'";
  message.append(text).append("' ").append(why);
  return InvalidArgumentError(std::move(message));
}

Status BadTime(std::string_view text) {
  return TimeError(text, "is not a time: use seconds since the epoch or ISO-8601 like 2026-12-15T10:00:00Z");
}

// Reads exactly `digits` decimal digits at text[pos...]; advances pos.
bool ReadDigits(std::string_view text, std::size_t& pos, int digits, int& value) {
  if (pos + static_cast<std::size_t>(digits) > text.size()) return false;
  value = 0;
  for (int i = 0; i < digits; ++i) {
    const char c = text[pos++];
    if (c < '0' || c > '9') return false;
    value = value * 10 + (c - '0');
  }
  return true;
}

bool Expect(std::string_view text, std::size_t& pos, char c) {
  if (pos >= text.size() || text[pos] != c) return false;
  ++pos;
  return true;
}

// ".123456" after the seconds: microseconds (digits past the sixth ignored).
bool ReadFraction(std::string_view text, std::size_t& pos, std::int64_t& micros) {
  micros = 0;
  if (pos >= text.size() || text[pos] != '.') return true;
  ++pos;
  int digits = 0;
  while (pos < text.size() && text[pos] >= '0' && text[pos] <= '9') {
    if (digits < 6) micros = micros * 10 + (text[pos] - '0');
    ++digits;
    ++pos;
  }
  for (int i = digits; i < 6; ++i) micros *= 10;
  return digits > 0;
}

// "Z", "+HH:MM" or "-HH:MM": the offset east of UTC in seconds.
bool ReadZone(std::string_view text, std::size_t& pos, std::int64_t& offset_s) {
  offset_s = 0;
  if (pos < text.size() && (text[pos] == 'Z' || text[pos] == 'z')) {
    ++pos;
    return true;
  }
  if (pos >= text.size() || (text[pos] != '+' && text[pos] != '-')) return false;
  const int sign = text[pos++] == '-' ? -1 : 1;
  int hours = 0, minutes = 0;
  if (!ReadDigits(text, pos, 2, hours) || !Expect(text, pos, ':') || !ReadDigits(text, pos, 2, minutes)) {
    return false;
  }
  if (hours > 23 || minutes > 59) return false;
  offset_s = sign * (hours * 3600 + minutes * 60);
  return true;
}

Result<std::int64_t> ParseIso(std::string_view text) {
  std::size_t pos = 0;
  int year = 0, month = 0, day = 0, hour = 0, minute = 0, second = 0;
  const bool fields = ReadDigits(text, pos, 4, year) && Expect(text, pos, '-') &&
                      ReadDigits(text, pos, 2, month) && Expect(text, pos, '-') &&
                      ReadDigits(text, pos, 2, day) && (Expect(text, pos, 'T') || Expect(text, pos, ' ')) &&
                      ReadDigits(text, pos, 2, hour) && Expect(text, pos, ':') &&
                      ReadDigits(text, pos, 2, minute) && Expect(text, pos, ':') &&
                      ReadDigits(text, pos, 2, second);
  std::int64_t micros = 0, offset_s = 0;
  if (!fields || !ReadFraction(text, pos, micros) || !ReadZone(text, pos, offset_s) || pos != text.size()) {
    return BadTime(text);
  }
  const std::chrono::year_month_day date{std::chrono::year(year),
                                         std::chrono::month(static_cast<unsigned>(month)),
                                         std::chrono::day(static_cast<unsigned>(day))};
  if (!date.ok() || hour > 23 || minute > 59 || second > 59) return BadTime(text);
  const std::int64_t days = std::chrono::sys_days(date).time_since_epoch().count();
  const std::int64_t seconds = days * 86400 + hour * 3600 + minute * 60 + second - offset_s;
  if (seconds < 0) return TimeError(text, "is before 1970");
  return seconds * 1000000 + micros;
}

Result<std::int64_t> ParseEpochSeconds(std::string_view text) {
  double seconds = 0;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), seconds);
  if (error != std::errc() || end != text.data() + text.size() || !std::isfinite(seconds)) {
    return BadTime(text);
  }
  if (seconds < 0 || seconds > kLastSecond) {
    return TimeError(text, "is outside 1970-9999");
  }
  return static_cast<std::int64_t>(std::llround(seconds * 1e6));
}

}  // namespace

Result<std::int64_t> ParseTimeUs(std::string_view text) {
  if (text.empty()) return BadTime(text);
  // Four digits and a dash can only be a date; plain numbers are seconds.
  if (text.size() > 4 && text[4] == '-') return ParseIso(text);
  return ParseEpochSeconds(text);
}

std::string FormatTimeUs(std::int64_t time_us) {
  if (time_us == 0) return "-";
  const std::int64_t seconds = time_us >= 0 ? time_us / 1000000 : (time_us - 999999) / 1000000;
  const std::int64_t millis = (time_us - seconds * 1000000) / 1000;
  const std::chrono::sys_days days{
      std::chrono::days(seconds >= 0 ? seconds / 86400 : (seconds - 86399) / 86400)};
  const std::int64_t in_day = seconds - days.time_since_epoch().count() * 86400;
  const std::chrono::year_month_day date(days);
  char text[64];
  std::snprintf(text, sizeof text, "%04d-%02u-%02uT%02lld:%02lld:%02lld.%03lldZ",
                static_cast<int>(date.year()), static_cast<unsigned>(date.month()),
                static_cast<unsigned>(date.day()), static_cast<long long>(in_day / 3600),
                static_cast<long long>(in_day / 60 % 60), static_cast<long long>(in_day % 60),
                static_cast<long long>(millis));
  return text;
}

std::int64_t NowUs() {
  return std::chrono::duration_cast<std::chrono::microseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

}  // namespace placerec::cli
