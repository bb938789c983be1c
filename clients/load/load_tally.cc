#include "clients/load/load_tally.h"

#include <algorithm>
#include <cmath>

namespace placerec::cli::load {
namespace {

double NearestRank(const std::vector<double>& sorted, double percentile) {
  const auto rank =
      static_cast<std::size_t>(std::ceil(percentile / 100.0 * static_cast<double>(sorted.size())));
  return sorted[std::clamp<std::size_t>(rank, 1, sorted.size()) - 1];
}

}  // namespace

void RobotTally::Merge(const RobotTally& other) {
  due += other.due;
  sent += other.sent;
  accepted += other.accepted;
  for (const auto& [code, n] : other.answers) answers[code] += n;
  dropped_flow_control += other.dropped_flow_control;
  dropped_window += other.dropped_window;
  dropped_busy += other.dropped_busy;
  unanswered += other.unanswered;
  for (const auto& [code, n] : other.stream_errors) stream_errors[code] += n;
  latency_ms.insert(latency_ms.end(), other.latency_ms.begin(), other.latency_ms.end());
}

long RobotTally::answered() const {
  long n = 0;
  for (const auto& [code, count] : answers) n += count;
  return n;
}

LatencySummary Summarize(std::vector<double> samples_ms) {
  if (samples_ms.empty()) return {};
  std::sort(samples_ms.begin(), samples_ms.end());
  return {NearestRank(samples_ms, 50), NearestRank(samples_ms, 95), NearestRank(samples_ms, 99),
          samples_ms.back()};
}

}  // namespace placerec::cli::load
