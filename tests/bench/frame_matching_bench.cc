// placerec-bench-frame-matching: the cost of step 5 against the whole
// current frame (core/places/frame_matcher.h), in one run on real
// descriptors: the Strecha photos through the default pipeline.
//
//   PLACEREC_DATA=/work/shared/data build/bin/placerec-bench-frame-matching
//   build/bin/placerec-bench-frame-matching --sets castle-P30 --gap 3
//
// Every ordered pair of frames (c, m) of a set at most --gap frames apart is
// one candidate comparison, as the place database makes it: m's stored
// descriptors (its salient objects) matched with all of c's. For each, on
// the same thread: the exhaustive search and the cells
// (core/places/descriptor_cells.h, default options unless --cell-rows,
// --probe-share or --refinements say otherwise), then the geometric check
// on the cells' match, once with the place database's own RANSAC
// (core/places/homography_ransac.h) and once with cv::findHomography. It
// prints median thread CPU times, the ratios, the share of the exhaustive
// search's correspondences the cells find too, and how the two RANSACs'
// inlier counts compare.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include "core/places/frame_matcher.h"
#include "core/places/place_database.h"
#include "core/segmentation/pipeline.h"
#include "tests/bench/bench_support.h"

namespace placerec {
namespace {

namespace fs = std::filesystem;

struct BenchArgs {
  std::string data;
  std::vector<std::string> sets = {"castle-P30", "Herz-Jesus-P25"};
  int gap = 4;  // frames apart at most: the pairs that share a view
  DescriptorCellsOptions cells;  // the cells timed against the exhaustive search
};

struct Frame {
  SceneDescription description;
  StoredScene stored;
};

std::vector<Frame> DescribeSet(const std::string& data, const std::string& set) {
  Pipeline pipeline(PipelineOptions{});
  std::vector<Frame> frames;
  for (const fs::path& path : bench::SortedJpegs(fs::path(data) / "strecha-768" / set / "images")) {
    Result<SceneDescription> scene = pipeline.DescribeEncoded(bench::ReadBytes(path));
    if (!scene.ok()) {
      std::fprintf(stderr, "%s: %s\n", path.c_str(), scene.status().message().c_str());
      continue;
    }
    StoredScene stored = ToStoredScene(*scene, RobotId{"bench"}, 0.0);
    frames.push_back(Frame{std::move(*scene), std::move(stored)});
  }
  return frames;
}

// Correspondences of `a` that `b` holds too (same point pair).
int Shared(const FrameMatch& a, const FrameMatch& b) {
  int shared = 0;
  for (std::size_t i = 0; i < a.points_query.size(); ++i) {
    for (std::size_t j = 0; j < b.points_query.size(); ++j) {
      if (a.points_query[i] == b.points_query[j] && a.points_other[i] == b.points_other[j]) {
        ++shared;
        break;
      }
    }
  }
  return shared;
}

struct Timings {
  std::vector<double> prepare_exact, prepare_cells, exact, cells, geometry, opencv_geometry;
  long pairs = 0, exact_correspondences = 0, shared_correspondences = 0, verified = 0, opencv_verified = 0;
  long ours_more = 0, opencv_more = 0;  // pairs where one RANSAC counted more inliers than the other
  double absolute_difference = 0;       // summed over the pairs, in inliers
};

// The inliers cv::findHomography's RANSAC finds (its default iterations and
// confidence), as GeometricInliers counted them before homography_ransac.
int OpenCvInliers(const FrameMatch& match, cv::Size size, const GeometricCheckOptions& g) {
  if (static_cast<int>(match.points_query.size()) < g.min_inliers) return 0;
  const double threshold = g.ransac_threshold * std::max(size.width, size.height);
  cv::Mat mask;
  const cv::Mat h = cv::findHomography(match.points_query, match.points_other, cv::RANSAC, threshold, mask);
  return h.empty() || mask.empty() ? 0 : cv::countNonZero(mask);
}

void CompareRansac(const FrameMatch& match, cv::Size size, const GeometricCheckOptions& g, Timings& t) {
  int ours = 0, opencv = 0;
  t.geometry.push_back(bench::ThreadCpuMsOf([&] { ours = GeometricInliers(match, size, g); }));
  t.opencv_geometry.push_back(bench::ThreadCpuMsOf([&] { opencv = OpenCvInliers(match, size, g); }));
  t.verified += ours >= g.min_inliers;
  t.opencv_verified += opencv >= g.min_inliers;
  t.ours_more += ours > opencv;
  t.opencv_more += opencv > ours;
  t.absolute_difference += std::abs(ours - opencv);
}

void RunSet(const std::vector<Frame>& frames, const BenchArgs& args, Timings& t) {
  const PlaceDatabaseOptions defaults;
  DescriptorCellsOptions exhaustive;
  exhaustive.exact_below = std::numeric_limits<int>::max();
  for (std::size_t ci = 0; ci < frames.size(); ++ci) {
    const QueryFrame query = QueryFrameOf(frames[ci].description);
    const cv::Size size = frames[ci].description.image_size;
    std::optional<FrameMatcher> exact, cells;
    t.prepare_exact.push_back(bench::ThreadCpuMsOf([&] { exact.emplace(query, defaults.frame_matching, exhaustive); }));
    t.prepare_cells.push_back(
        bench::ThreadCpuMsOf([&] { cells.emplace(query, defaults.frame_matching, args.cells); }));
    for (std::size_t mi = 0; mi < frames.size(); ++mi) {
      const std::size_t apart = mi > ci ? mi - ci : ci - mi;
      if (apart == 0 || apart > static_cast<std::size_t>(args.gap)) continue;
      const std::vector<StoredObject>& m = frames[mi].stored.objects;
      FrameMatch exact_match, cells_match;
      t.exact.push_back(bench::ThreadCpuMsOf([&] { exact_match = exact->Match(m); }));
      t.cells.push_back(bench::ThreadCpuMsOf([&] { cells_match = cells->Match(m); }));
      CompareRansac(cells_match, size, defaults.geometry, t);
      ++t.pairs;
      t.exact_correspondences += static_cast<long>(exact_match.points_query.size());
      t.shared_correspondences += Shared(exact_match, cells_match);
    }
  }
}

int Run(const BenchArgs& args) {
  Timings t;
  for (const std::string& set : args.sets) {
    const std::vector<Frame> frames = DescribeSet(args.data, set);
    std::printf("%s: %zu frames\n", set.c_str(), frames.size());
    RunSet(frames, args, t);
  }
  if (t.pairs == 0) {
    std::fprintf(stderr, "no photos found under %s\n", args.data.c_str());
    return 1;
  }
  const double exact = bench::Median(t.exact), cells = bench::Median(t.cells);
  std::printf("\nper candidate (median of %ld pairs at most %d frames apart, thread CPU ms):\n", t.pairs, args.gap);
  std::printf("  frame prepared, once a decision: exhaustive %.3f, cells %.3f\n", bench::Median(t.prepare_exact),
              bench::Median(t.prepare_cells));
  std::printf("  matching: exhaustive %.3f, cells %.3f, exhaustive / cells %.1fx\n", exact, cells, exact / cells);
  std::printf("  correspondences of the exhaustive search the cells find too: %.1f%% (%ld of %ld)\n",
              100.0 * static_cast<double>(t.shared_correspondences) / static_cast<double>(t.exact_correspondences),
              t.shared_correspondences, t.exact_correspondences);
  const double ours = bench::Median(t.geometry), opencv = bench::Median(t.opencv_geometry);
  std::printf("  geometric check (RANSAC homography) on the cells' match: ours %.3f, cv::findHomography %.3f, "
              "%.1fx\n", ours, opencv, opencv / ours);
  std::printf("  pairs past the inlier floor: ours %ld, cv::findHomography %ld; ours counted more on %ld pairs, "
              "OpenCV on %ld, mean |difference| %.2f inliers\n", t.verified, t.opencv_verified, t.ours_more,
              t.opencv_more, t.absolute_difference / static_cast<double>(t.pairs));
  return 0;
}

}  // namespace
}  // namespace placerec

int main(int argc, char** argv) {
  placerec::BenchArgs args;
  args.data = placerec::bench::DefaultDataDir();
  CLI::App app{"Step 5 against the whole frame: exhaustive search against cells"};
  app.add_option("--data", args.data, "shared data folder (default $PLACEREC_DATA or ../shared/data)");
  app.add_option("--sets", args.sets, "Strecha sets under strecha-768/")->capture_default_str();
  app.add_option("--gap", args.gap, "pairs at most this many frames apart")->check(CLI::Range(1, 100))->capture_default_str();
  app.add_option("--cell-rows", args.cells.rows_per_cell, "the frame's rows per cell")->capture_default_str();
  app.add_option("--probe-share", args.cells.probe_share, "share of the cells searched")->capture_default_str();
  app.add_option("--refinements", args.cells.refinements, "k-means steps")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  cv::setNumThreads(1);
  return placerec::Run(args);
}
