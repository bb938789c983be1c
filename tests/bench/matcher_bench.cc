// placerec-bench-matcher: the per-candidate cost of step 5's scene matching
// (MatchSceneObjects) before and after the integer kernel, in one run, on
// real descriptors: the Strecha photos through the default pipeline.
//
//   PLACEREC_DATA=/work/shared/data build/bin/placerec-bench-matcher
//   build/bin/placerec-bench-matcher --sets castle-P30 --repeat 5
//
// Every ordered pair of scenes (c, m) of a set is one candidate comparison.
// For each, in turn and on the same thread: the old matcher (BFMatcher on
// float copies, tests/core/places/object_matcher_reference.h), the new one-shot
// MatchSceneObjects, and SceneMatcher::Match with c prepared once (as
// PlaceDatabase does for all of a frame's candidates); then the geometric
// check step 5 runs on the match (RANSAC fundamental matrix, default
// options). Single object pairs (ObjectCorrespondences, the range tree's
// verification) are timed old against new the same way. Results of old and
// new are compared and every difference is counted. Times are the calling
// thread's CPU time (CLOCK_THREAD_CPUTIME_ID), so other processes on a
// shared machine slow a run down without inflating its figures much.
#include <cstdio>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include "core/places/descriptor_distance.h"
#include "core/places/object_matcher.h"
#include "core/places/place_database.h"
#include "core/segmentation/pipeline.h"
#include "tests/bench/bench_support.h"
#include "tests/core/places/object_matcher_reference.h"

namespace placerec {
namespace {

namespace fs = std::filesystem;

struct BenchArgs {
  std::string data;
  std::vector<std::string> sets = {"castle-P30", "Herz-Jesus-P25", "fountain-P11"};
  int repeat = 3;
};

std::vector<StoredScene> DescribeSet(const std::string& data, const std::string& set) {
  Pipeline pipeline(PipelineOptions{});
  std::vector<StoredScene> scenes;
  for (const fs::path& path : bench::SortedJpegs(fs::path(data) / "strecha-768" / set / "images")) {
    Result<SceneDescription> scene = pipeline.DescribeEncoded(bench::ReadBytes(path));
    if (!scene.ok()) {
      std::fprintf(stderr, "%s: %s\n", path.c_str(), scene.status().message().c_str());
      continue;
    }
    scenes.push_back(ToStoredScene(*scene, RobotId{"bench"}, 0.0));
  }
  return scenes;
}

bool SameMatch(const SceneMatch& a, const SceneMatch& b) {
  return a.pairs == b.pairs && a.points_query == b.points_query && a.points_other == b.points_other;
}

// Step 5's geometric check as PlaceDatabase::GeometricInliers runs it with
// the default options.
int GeometricInliers(const SceneMatch& match) {
  const GeometricCheckOptions g;
  if (static_cast<int>(match.points_query.size()) < g.min_inliers) return 0;
  try {
    cv::Mat mask;
    const cv::Mat model = cv::findFundamentalMat(match.points_query, match.points_other, cv::FM_RANSAC,
                                                 g.ransac_threshold * 768.0, 0.99, mask);
    return model.empty() || mask.empty() ? 0 : cv::countNonZero(mask);
  } catch (const cv::Exception&) {
    return 0;
  }
}

struct Timings {
  std::vector<double> old_match, new_match, prepared_match, prepare, ransac;
  std::vector<double> old_object, new_object;
  std::vector<double> rows_c, rows_m;
  long candidates = 0, differing_matches = 0, object_pairs = 0, differing_objects = 0;
};

void RunSet(const std::vector<StoredScene>& scenes, const ObjectMatchOptions& options, Timings& t) {
  for (std::size_t ci = 0; ci < scenes.size(); ++ci) {
    const StoredScene& c = scenes[ci];
    std::optional<SceneMatcher> matcher;
    t.prepare.push_back(bench::ThreadCpuMsOf([&] { matcher.emplace(c.objects, options); }));
    for (std::size_t mi = 0; mi < scenes.size(); ++mi) {
      if (mi == ci) continue;
      const StoredScene& m = scenes[mi];
      SceneMatch old_result, new_result, prepared_result;
      t.old_match.push_back(bench::ThreadCpuMsOf([&] { old_result = reference::MatchSceneObjects(c.objects, m.objects, options); }));
      t.new_match.push_back(bench::ThreadCpuMsOf([&] { new_result = MatchSceneObjects(c.objects, m.objects, options); }));
      t.prepared_match.push_back(bench::ThreadCpuMsOf([&] { prepared_result = matcher->Match(m.objects); }));
      if (static_cast<int>(prepared_result.points_query.size()) >= GeometricCheckOptions{}.min_inliers) {
        t.ransac.push_back(bench::ThreadCpuMsOf([&] { (void)GeometricInliers(prepared_result); }));
      }
      ++t.candidates;
      if (!SameMatch(old_result, new_result) || !SameMatch(old_result, prepared_result)) ++t.differing_matches;
      int rows_c = 0, rows_m = 0;
      for (const StoredObject& o : c.objects) rows_c += o.sift_count();
      for (const StoredObject& o : m.objects) rows_m += o.sift_count();
      t.rows_c.push_back(rows_c);
      t.rows_m.push_back(rows_m);
    }
    // Single objects against the next scene's, as the range tree verifies them.
    const StoredScene& next = scenes[(ci + 1) % scenes.size()];
    for (const StoredObject& a : c.objects) {
      for (const StoredObject& b : next.objects) {
        int old_n = 0, new_n = 0;
        t.old_object.push_back(bench::ThreadCpuMsOf([&] { old_n = reference::ObjectCorrespondences(a, b, options); }));
        t.new_object.push_back(bench::ThreadCpuMsOf([&] { new_n = ObjectCorrespondences(a, b, options); }));
        ++t.object_pairs;
        if (old_n != new_n) ++t.differing_objects;
      }
    }
  }
}

// The distance kernels alone on one scene pair: median ms of FindNearestTwo.
void TimeKernels(const std::vector<StoredScene>& scenes) {
  if (scenes.size() < 2) return;
  const StackedDescriptors a(scenes[0].objects);
  const StackedDescriptors b(scenes[1].objects);
  std::vector<NearestTwo> nearest(static_cast<std::size_t>(a.rows.rows()));
  std::vector<int> back(static_cast<std::size_t>(b.rows.rows()));
  std::printf("distance kernels, %d x %d descriptors (FindNearestTwo, median of 20; 'mutual': with the\n"
              "nearest query of every train row too):\n", a.rows.rows(), b.rows.rows());
  for (const DistanceKernel k : AllDistanceKernels()) {
    if (!KernelSupported(k)) continue;
    // The rows in the form this kernel reads, as on a CPU where it is the best.
    const DescriptorRows query = a.rows.InForm(DescriptorRows::FormFor(k));
    const DescriptorRows train = b.rows.InForm(DescriptorRows::FormFor(k));
    std::vector<double> one_way, mutual;
    for (int i = 0; i < 20; ++i) {
      one_way.push_back(bench::ThreadCpuMsOf([&] { FindNearestTwo(query, train, nearest, {}, k); }));
      mutual.push_back(bench::ThreadCpuMsOf([&] { FindNearestTwo(query, train, nearest, back, k); }));
    }
    std::printf("  %-9s %7.3f ms, mutual %7.3f ms\n", KernelName(k), bench::Median(one_way), bench::Median(mutual));
  }
}

int Run(const BenchArgs& args) {
  const ObjectMatchOptions options;
  Timings t;
  std::vector<StoredScene> first_set;
  for (const std::string& set : args.sets) {
    std::vector<StoredScene> scenes = DescribeSet(args.data, set);
    std::printf("%s: %zu scenes\n", set.c_str(), scenes.size());
    if (scenes.empty()) continue;
    for (int r = 0; r < args.repeat; ++r) RunSet(scenes, options, t);
    if (first_set.empty()) first_set = std::move(scenes);
  }
  if (t.candidates == 0) {
    std::fprintf(stderr, "no photos found under %s\n", args.data.c_str());
    return 1;
  }
  const double old_ms = bench::Median(t.old_match);
  const double prepared_ms = bench::Median(t.prepared_match);
  std::printf("\nkernel in use: %s; median descriptors per scene %.0f\n", KernelName(BestDistanceKernel()),
              bench::Median(t.rows_c));
  std::printf("per candidate scene (median of %ld comparisons, %d repeats):\n", t.candidates, args.repeat);
  std::printf("  old MatchSceneObjects (BFMatcher, float copies)   %8.3f ms\n", old_ms);
  std::printf("  new MatchSceneObjects (one-shot)                  %8.3f ms\n", bench::Median(t.new_match));
  std::printf("  new SceneMatcher::Match (c prepared once)         %8.3f ms\n", prepared_ms);
  std::printf("  old / new (prepared)                              %8.1fx\n", old_ms / prepared_ms);
  std::printf("  SceneMatcher construction, once per frame         %8.3f ms\n", bench::Median(t.prepare));
  std::printf("  geometric check (RANSAC F), %zu of the candidates  %8.3f ms\n", t.ransac.size(),
              bench::Median(t.ransac));
  std::printf("  matches differing from the old matcher: %ld of %ld\n", t.differing_matches, t.candidates);
  const double old_object_us = 1000.0 * bench::Median(t.old_object);
  const double new_object_us = 1000.0 * bench::Median(t.new_object);
  std::printf("per object pair (ObjectCorrespondences, median of %ld):\n", t.object_pairs);
  std::printf("  old %.1f us, new %.1f us, old / new %.1fx; differing counts: %ld\n", old_object_us, new_object_us,
              old_object_us / new_object_us, t.differing_objects);
  TimeKernels(first_set);
  return t.differing_matches == 0 && t.differing_objects == 0 ? 0 : 2;
}

}  // namespace
}  // namespace placerec

int main(int argc, char** argv) {
  placerec::BenchArgs args;
  args.data = placerec::bench::DefaultDataDir();
  CLI::App app{"Per-candidate cost of step 5's scene matching, old matcher against new, on the Strecha photos"};
  app.add_option("--data", args.data, "shared data folder (default $PLACEREC_DATA or ../shared/data)");
  app.add_option("--sets", args.sets, "Strecha sets under strecha-768/")->capture_default_str();
  app.add_option("--repeat", args.repeat, "times every pair is timed")->check(CLI::Range(1, 100))->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  cv::setNumThreads(1);  // BFMatcher would otherwise spread over the cores: compare single-thread costs
  return placerec::Run(args);
}
