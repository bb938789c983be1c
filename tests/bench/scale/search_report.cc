#include "tests/bench/scale/search_report.h"

#include <cmath>
#include <cstdio>

#include "tests/bench/scale/process_memory.h"

namespace placerec::bench::scale {
namespace {

double PerScene(std::size_t bytes, int scenes) { return Kb(static_cast<double>(bytes) / std::max(1, scenes)); }

void PrintRow(const Row& r, int queries) {
  const int false_answers = r.o.corridor_found + r.o.shuffled_found;
  std::printf("%-11s %8d | %7.2f %7.2f | %7.2f %7.2f | %7.2f %7.2f | %3d/%-3d %4d/%-3d | %8.2f %9.0f %9.0f %9.0f | "
              "%8.1f %8.1f %8.1f | %7.1f %7.0f | %7ld\n",
              r.search.c_str(), r.size, r.o.matched_ms, r.o.matched_p99, r.o.corridor_ms, r.o.corridor_p99,
              r.o.shuffled_ms, r.o.shuffled_p99, r.o.matched_hits, queries, false_answers, 2 * queries,
              r.bm.probe_ms, r.bm.sketches_per_probe, r.bm.bucket_entries_per_probe, r.bm.window_per_probe,
              PerScene(r.stats.memory_bytes, r.size), PerScene(r.index_bytes, r.size),
              PerScene(r.ours_rss_anon, r.size), r.ours_fill_s, 1e6 * r.ours_fill_s / std::max(1, r.size),
              r.query_major_faults);
}

}  // namespace

void ReportSearches(const std::vector<std::string>& searches,
                    const std::map<std::string, std::map<int, Row>>& rows_by_search, int queries) {
  std::printf("\nsearches inside the SIFT-count window, side by side (ms after extraction, median / p99)\n");
  std::printf("%-11s %8s | %15s | %15s | %15s | %7s %8s | %8s %9s %9s %9s | %8s %8s %8s | %7s %7s | %7s\n", "search",
              "scenes", "matched", "unmatched-uc", "unmatched-us", "found", "false", "probe-ms", "sketch/o",
              "entries/o", "window/o", "KB/scene", "index-KB", "anon-KB", "fill-s", "us/scn", "majflt");
  for (const std::string& search : searches) {
    const auto it = rows_by_search.find(search);
    if (it == rows_by_search.end()) continue;
    for (const auto& [size, r] : it->second) {
      if (r.ours) PrintRow(r, queries);
    }
  }
  std::printf("  found = matched queries whose first answer is a scene of their photo; false = unmatched queries "
              "(corridor, shuffled) answered at all;\n"
              "  probe-ms = the search and verification of every matched query object (shadow index, median); "
              "sketch/o = landmarks whose sketch was judged, entries/o = bucket entries read,\n"
              "  window/o = landmarks in the SIFT-count window, each per query object (matched queries); KB/scene = "
              "the database's memory_bytes, index-KB = the landmark index's (range tree, sketches,\n"
              "  buckets), anon-KB = the process's anonymous resident memory, each per stored scene; fill-s = "
              "Restore of every scene so far (the rebuild's work without SQLite), us/scn = per scene;\n"
              "  majflt = page faults that read from disk during the timed queries (descriptors of the mapped file "
              "the page cache no longer held).\n");
  std::printf("\ngrowth of the matched query's median, smallest to largest size\n");
  for (const std::string& search : searches) {
    const auto it = rows_by_search.find(search);
    if (it == rows_by_search.end()) continue;
    std::vector<const Row*> measured;
    for (const auto& [size, r] : it->second) {
      if (r.ours) measured.push_back(&r);
    }
    if (measured.size() < 2) continue;
    const Row& first = *measured.front();
    const Row& last = *measured.back();
    std::printf("  %-11s %d -> %d scenes: matched %.2fx, unmatched (shuffled) %.2fx\n", search.c_str(), first.size,
                last.size, last.o.matched_ms / first.o.matched_ms, last.o.shuffled_ms / first.o.shuffled_ms);
  }
}

}  // namespace placerec::bench::scale
