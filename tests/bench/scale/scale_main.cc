// placerec-bench-scale: query time and memory of the place database against
// the full-SIFT FLANN baseline as the number of stored scenes grows (the
// figures of Fig. 6 of the paper).
//
//   PLACEREC_DATA=/work/shared/data build/bin/placerec-bench-scale
//   build/bin/placerec-bench-scale --sizes 1000,10000 --baseline-sizes 1000 --csv scale.csv
//   build/bin/placerec-bench-scale --skip-baseline --searches scan,buckets-r1,buckets-r2 --descriptor-dir /tmp
//
// The 66 Strecha photos are described once (Pipeline, default options, and
// SiftExtractor for each photo's full descriptor set). Synthetic scene i is
// photo i mod 66, perturbed so that every scene is distinct: each descriptor
// value gets uniform integer noise in [-noise, noise] (clamped to 0..255),
// each salient object is kept with probability 0.9 and each keypoint moves
// by up to 2 px. The place database is filled with hand-made decisions
// (Restore, no Decide) in which every object is an index object founding its
// own landmark: the worst case for query time. The baseline gets the same
// noise on the photo's full SIFT descriptors.
//
// Only PlaceDatabase::Query and SiftDatabase::Query are timed (extraction
// excluded; the FLANN index is built by an untimed warm-up query). OpenCV
// runs on --opencv-threads threads (1 by default: FLANN's search is single
// threaded, BFMatcher is not); baseline sizes whose estimated peak memory exceeds
// --baseline-budget-gb are skipped and extrapolated, labelled as such.
//
// This file: the command line and the run in order. The scenes and queries
// are made in scenes.*, the two databases measured in baseline_run.* and
// ours_run.* (both through interleaved.h), the tables printed in report.*.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <opencv2/core.hpp>

#include "core/segmentation/pipeline.h"
#include "core/sift.h"
#include "tests/bench/bench_support.h"
#include "tests/bench/scale/baseline_run.h"
#include "tests/bench/scale/ours_run.h"
#include "tests/bench/scale/process_memory.h"
#include "tests/bench/scale/report.h"
#include "tests/bench/scale/scale_bench.h"
#include "tests/bench/scale/scenes.h"
#include "tests/bench/scale/search_report.h"

namespace placerec::bench::scale {
namespace {

int Run(const BenchArgs& args) {
  const auto start = Clock::now();
  cv::setNumThreads(args.opencv_threads);
  for (const std::vector<int>* v : {&args.sizes, &args.baseline_sizes}) {
    for (int n : *v) {
      if (n < 1) {
        std::fprintf(stderr, "sizes must be positive\n");
        return 2;
      }
    }
  }
  if (args.sizes.empty() || args.searches.empty()) {
    std::fprintf(stderr, "--sizes and --searches must not be empty\n");
    return 2;
  }
  for (std::size_t i = 0; i < args.searches.size(); ++i) {
    const std::string& search = args.searches[i];
    if (std::find(args.searches.begin(), args.searches.begin() + static_cast<long>(i), search) !=
        args.searches.begin() + static_cast<long>(i)) {
      std::fprintf(stderr, "--searches names %s twice\n", search.c_str());
      return 2;
    }
    LandmarkIndexOptions index;
    if (Status s = ApplySearch(search, index); !s.ok()) {
      std::fprintf(stderr, "%s\n", s.message().c_str());
      return 2;
    }
  }
  const PipelineOptions pipeline_options;
  if (Status s = pipeline_options.Validate(); !s.ok()) {
    std::fprintf(stderr, "pipeline options: %s\n", s.message().c_str());
    return 1;
  }
  Pipeline pipeline(pipeline_options);
  SiftExtractor sift(pipeline_options.sift);

  Result<std::vector<Photo>> described = DescribeStrechaPhotos(args.data, pipeline, sift);
  if (!described.ok()) {
    std::fprintf(stderr, "%s\n", described.status().message().c_str());
    return 1;
  }
  const std::vector<Photo>& photos = *described;
  double photo_objects = 0, photo_kept = 0, photo_full = 0;
  for (const Photo& p : photos) {
    photo_objects += static_cast<double>(p.description.salient_objects.size());
    photo_kept += ObjectDescriptors(p.description);
    photo_full += p.full.rows;
  }
  const double np = static_cast<double>(photos.size());
  std::fprintf(stderr, "described %zu photos in %.1f s: %.1f objects, %.0f object descriptors, %.0f full (means)\n",
               photos.size(), Ms(start, Clock::now()) / 1000.0, photo_objects / np, photo_kept / np, photo_full / np);

  // Queries: the same sets at every size and for both databases.
  Result<QuerySet> queries = MakeQueries(args, photos, pipeline, sift);
  if (!queries.ok()) {
    std::fprintf(stderr, "%s\n", queries.status().message().c_str());
    return 1;
  }
  const QuerySet& q = *queries;

  std::map<int, Row> rows;
  // Baseline first: its big matrices go back to the system when freed, so
  // the two databases never share the memory budget.
  if (!args.skip_baseline && !args.baseline_sizes.empty()) {
    if (int rc = RunBaseline(args, photos, q, rows); rc != 0) return rc;
  }
  ResetPeakRss();
  // One database per search, one after another (never two in memory); the
  // first search fills the rows beside the baseline's in the main tables.
  std::map<std::string, std::map<int, Row>> rows_by_search;
  for (const std::string& search : args.searches) {
    std::map<int, Row>& into = search == args.searches.front() ? rows : rows_by_search[search];
    if (int rc = RunOurs(args, search, photos, q, into); rc != 0) return rc;
  }
  rows_by_search[args.searches.front()] = rows;
  const std::size_t ours_peak = PeakRssBytes();
  const int rc = Report(args, rows, q, photo_objects / np, photo_kept / np, photo_full / np);
  ReportSearches(args.searches, rows_by_search, args.queries);
  std::printf("\npeak RSS of the phase filling ours (VmHWM): %.2f GB\n", Gb(ours_peak));
  std::printf("peak RSS (VmHWM over the whole run) %.2f GB; wall time %.1f s\n", Gb(OverallPeakRssBytes()),
              Ms(start, Clock::now()) / 1000.0);
  return rc;
}

}  // namespace
}  // namespace placerec::bench::scale

int main(int argc, char** argv) {
  placerec::bench::scale::BenchArgs args;
  args.data = placerec::bench::DefaultDataDir();
  CLI::App app{"Query time and memory of the place database against the full-SIFT FLANN baseline, by size"};
  app.add_option("--data", args.data, "shared data folder (default $PLACEREC_DATA or ../shared/data)");
  app.add_option("--sizes", args.sizes, "stored scenes at which ours is measured (one database grown)")
      ->delimiter(',')
      ->capture_default_str();
  app.add_option("--baseline-sizes", args.baseline_sizes,
                 "stored scenes at which the full-SIFT baseline is measured (subject to --baseline-budget-gb)")
      ->delimiter(',')
      ->capture_default_str();
  app.add_option("--queries", args.queries, "queries of each kind per size")->check(CLI::Range(1, 1000))->capture_default_str();
  app.add_option("--noise", args.noise, "descriptor noise: uniform integer in [-noise, noise]")
      ->check(CLI::Range(0, 128))
      ->capture_default_str();
  app.add_option("--seed", args.seed, "random seed")->capture_default_str();
  app.add_option("--baseline-budget-gb", args.baseline_budget_gb,
                 "skip baseline sizes whose estimated peak memory exceeds this (GiB)")
      ->capture_default_str();
  app.add_flag("!--no-breakdown", args.breakdown, "skip the shadow landmark index (probe counts, probe time)");
  app.add_option("--opencv-threads", args.opencv_threads, "cv::setNumThreads for the whole run")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  app.add_flag("--skip-baseline", args.skip_baseline, "measure ours only");
  app.add_option("--searches", args.searches,
                 "searches inside the SIFT-count window, each on its own database in turn: scan, or buckets-rR[xS] "
                 "(R rows a band, bands cut from S sketches; the first also in the tables beside the baseline)")
      ->delimiter(',')
      ->capture_default_str();
  app.add_option("--descriptor-dir", args.descriptor_dir,
                 "keep the stored descriptors in a file mapping (an unlinked temporary file in this folder) "
                 "instead of anonymous memory, as a rebuilt server does");
  app.add_option("--csv", args.csv, "write the rows to this CSV file");
  CLI11_PARSE(app, argc, argv);
  return placerec::bench::scale::Run(args);
}
