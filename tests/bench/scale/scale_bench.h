// What the pieces of placerec-bench-scale share: its arguments, the fixed
// shape of the synthetic fleet, and the rows it measures (one per database
// size, ours and the full-SIFT baseline side by side).
#pragma once

#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "core/places/place_database.h"

namespace placerec::bench::scale {

using Clock = std::chrono::steady_clock;

inline double Ms(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

inline constexpr int kRobots = 50;
inline constexpr double kSecondsPerScene = 10.0;
inline constexpr int kMaxResults = 10;

// The random streams (StreamSeed kinds): each item of each stream its own seed.
enum SeedKind : std::uint64_t { kSceneSeed = 1, kSceneSiftSeed = 2, kQuerySeed = 3, kQuerySiftSeed = 4, kShuffleSeed = 5 };

struct BenchArgs {
  std::string data;
  std::vector<int> sizes = {1000, 10000, 100000};
  std::vector<int> baseline_sizes = {1000, 2000, 5000, 10000};
  int queries = 20;
  int noise = 6;
  std::uint64_t seed = 20240;
  double baseline_budget_gb = 12.5;
  bool breakdown = true;
  bool skip_baseline = false;
  // The searches inside the SIFT-count window measured one after another,
  // each on a database of its own (ours_run.h, ParseSearch).
  std::vector<std::string> searches = {"scan"};
  // When set, the stored descriptors lie in a file mapping under this folder
  // (mapped_descriptors.h) instead of anonymous memory.
  std::string descriptor_dir;
  int opencv_threads = 1;
  std::string csv;
};

// One database's answers to the query sets at one size.
struct Measure {
  double matched_ms = std::nan("");
  double corridor_ms = std::nan("");
  double shuffled_ms = std::nan("");
  double matched_p99 = std::nan("");
  double corridor_p99 = std::nan("");
  double shuffled_p99 = std::nan("");
  int matched_hits = 0;       // top result is a scene of the query's photo
  int matched_found = 0;      // any result
  int corridor_found = 0;     // any result (false positives)
  int shuffled_found = 0;
  double matched_results = 0; // mean results returned
};

// Where ours spends a query before step 5 (ours_run.h, Breakdown).
struct ProbeBreakdown {
  double probe_ms = std::nan("");      // FindBest of every query object (median)
  double verify_ms = std::nan("");     // of which ratio-test verification (estimate, median)
  double to_stored_ms = std::nan("");  // ToStoredScene of the query (median)
  double window_per_probe = std::nan("");
  double verified_per_probe = std::nan("");
  double sketches_per_probe = std::nan("");        // landmarks whose sketch was judged
  double bucket_entries_per_probe = std::nan("");  // bucket entries read (bucket search)
  double candidates = std::nan("");    // scenes voted for (mean)
};

struct Row {
  int size = 0;
  // ours
  bool ours = false;
  std::string search;  // the search inside the window (BenchArgs::searches)
  Measure o;
  PlaceDatabaseStats stats;
  std::size_t ours_rss = 0;
  std::size_t ours_rss_anon = 0;  // RssAnon: what the mapped descriptor file does not hold
  std::size_t ours_rss_file = 0;  // RssFile: mapped file pages resident
  std::size_t index_bytes = 0;
  long query_major_faults = 0;    // page faults that read from disk while the query sets ran    // the shadow landmark index's memory_bytes (range tree, sketches, buckets)
  double ours_fill_s = 0;
  // breakdown of ours (shadow index): matched and shuffled queries
  ProbeBreakdown bm, bs;
  // baseline
  bool baseline = false;
  std::string baseline_note;  // "measured", "skipped", "extrapolated ..."
  Measure b;
  std::size_t baseline_bytes = 0;
  std::size_t baseline_scenes = 0;
  std::size_t baseline_rows = 0;
  std::size_t baseline_rss = 0;
  std::size_t baseline_peak = 0;
  double baseline_build_s = 0;
};

}  // namespace placerec::bench::scale
