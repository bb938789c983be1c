#include "tests/bench/scale/baseline_run.h"

#include <malloc.h>

#include <algorithm>
#include <cstdio>
#include <memory>
#include <string>

#include "core/places/sift_database.h"
#include "tests/bench/bench_support.h"
#include "tests/bench/scale/interleaved.h"
#include "tests/bench/scale/process_memory.h"

namespace placerec::bench::scale {
namespace {

struct BaselineEstimate {
  double rows = 0;
  double peak_bytes = 0;
};

// Stored rows are CV_32F whatever is added; FLANN keeps a clone of the matrix
// (features_clone) and 2 nodes per row per tree; filling reallocates the
// matrix (old + new copy alive at once).
BaselineEstimate EstimateBaseline(int size, double mean_rows, int kd_trees) {
  BaselineEstimate e;
  e.rows = size * mean_rows;
  const double matrix = e.rows * 128 * sizeof(float);
  const double steady = 2 * matrix + e.rows * (2 * sizeof(int) + kd_trees * 2.0 * 24);
  const double fill = 2 * matrix;
  e.peak_bytes = std::max(steady, fill) + 0.5e9;  // photos, queries, allocator slack
  return e;
}

Measure QueryBaseline(SiftDatabase& db, const QuerySet& q, int photos) {
  return Interleaved(q, photos, [&](int kind, std::size_t k) {
    const cv::Mat& d = kind == 0 ? q.matched_full[k] : kind == 1 ? q.corridor_full[k] : q.shuffled_full[k];
    return db.Query(d, kMaxResults);
  });
}

}  // namespace

int RunBaseline(const BenchArgs& args, const std::vector<Photo>& photos, const QuerySet& q,
                std::map<int, Row>& rows) {
  const SiftDatabaseOptions options;
  double mean_rows = 0;
  for (const Photo& p : photos) mean_rows += p.full.rows;
  mean_rows /= static_cast<double>(photos.size());
  const int n_photos = static_cast<int>(photos.size());
  for (int size : args.baseline_sizes) {
    Row& row = rows[size];
    row.size = size;
    const BaselineEstimate est = EstimateBaseline(size, mean_rows, options.kd_trees);
    if (est.peak_bytes > args.baseline_budget_gb * 1024.0 * 1024.0 * 1024.0) {
      row.baseline_note = "skipped";
      std::fprintf(stderr,
                   "baseline %d scenes: skipped, estimated peak %.1f GB (%.0f rows as CV_32F, matrix + FLANN "
                   "clone + kd-trees) > budget %.1f GB\n",
                   size, Gb(static_cast<std::size_t>(est.peak_bytes)), est.rows, args.baseline_budget_gb);
      continue;
    }
    ResetPeakRss();
    // A fresh database per size, so that the previous FLANN index is not
    // alive while the matrix grows.
    auto db = std::make_unique<SiftDatabase>(options);
    const auto fill_start = Clock::now();
    int next_report = 1;
    for (int i = 0; i < size; ++i) {
      const Photo& photo = photos[static_cast<std::size_t>(i % n_photos)];
      Rng rng(StreamSeed(args.seed, kSceneSiftSeed, static_cast<std::uint64_t>(i)));
      cv::Mat noisy;
      AddNoise(photo.full, args.noise, rng, noisy, CV_8U);
      if (Status s = db->Add(SceneId{i + 1}, RobotId{"bench-" + std::to_string(i % kRobots)},
                             i * kSecondsPerScene, noisy);
          !s.ok()) {
        std::fprintf(stderr, "baseline Add: %s\n", s.message().c_str());
        return 1;
      }
      if (static_cast<long>(i + 1) * 10 >= static_cast<long>(next_report) * size) {
        std::fprintf(stderr, "  baseline fill %d/%d (%d%%), %.1f s, RSS %.2f GB\n", i + 1, size,
                     next_report * 10, Ms(fill_start, Clock::now()) / 1000.0, Gb(RssBytes()));
        ++next_report;
      }
    }
    // Untimed warm-up: builds the FLANN index.
    const auto build_start = Clock::now();
    if (Result<std::vector<Loop>> r = db->Query(q.matched_full.front(), kMaxResults); !r.ok()) {
      std::fprintf(stderr, "baseline warm-up: %s\n", r.status().message().c_str());
      return 1;
    }
    row.baseline_build_s = Ms(build_start, Clock::now()) / 1000.0;
    std::fprintf(stderr, "  baseline %d scenes: FLANN build + warm-up %.1f s, RSS %.2f GB\n", size,
                 row.baseline_build_s, Gb(RssBytes()));
    row.baseline_rss = RssBytes();
    row.b = QueryBaseline(*db, q, n_photos);
    row.baseline = true;
    row.baseline_note = "measured";
    row.baseline_bytes = db->memory_bytes();
    row.baseline_scenes = db->scenes();
    row.baseline_rows = db->descriptors();
    row.baseline_peak = PeakRssBytes();
    db.reset();
    malloc_trim(0);
    std::fprintf(stderr, "baseline %d scenes: matched %.2f ms, unmatched %.2f / %.2f ms\n", size,
                 row.b.matched_ms, row.b.corridor_ms, row.b.shuffled_ms);
  }
  return 0;
}

}  // namespace placerec::bench::scale
