// placerec-bench-pipeline: per-stage median times of the core pipeline on the
// shared Strecha photos, the ratio pipeline total / SIFT alone measured in
// the same run, and the storage efficiency of Table 1 of the paper.
//
//   build/bin/placerec-bench-pipeline                 # default mode, 3 Strecha sets
//   build/bin/placerec-bench-pipeline --rw-mode pixel # the pixel-lattice mode
//   build/bin/placerec-bench-pipeline --compare-modes # how often the two modes agree
//
// Single thread, one image at a time; SIFT alone runs on the same decoded
// image right before each pipeline run, so drift on a shared machine hits
// both alike.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "core/flags/pipeline_flags.h"
#include "core/segmentation/color.h"
#include "core/segmentation/jigsaw.h"
#include "core/segmentation/pipeline.h"
#include "core/segmentation/random_walker.h"
#include "core/segmentation/sky_ground.h"
#include "core/segmentation/superpixel_graph.h"
#include "core/sift.h"
#include "tests/bench/bench_support.h"

namespace placerec {
namespace {

namespace fs = std::filesystem;
using bench::Median;
using bench::ReadBytes;

struct BenchArgs {
  std::string data;
  std::vector<std::string> sets = {"castle-P30", "Herz-Jesus-P25", "fountain-P11"};
  int repeat = 1;
  bool compare_modes = false;
  int reference_side = 0;  // > 0: compare with the pipeline at this working side
  cli::PipelineFlags pipeline;
};

std::vector<fs::path> Images(const std::string& data, const std::string& set) {
  return bench::SortedJpegs(fs::path(data) / "strecha-768" / set / "images");
}

struct Totals {
  long objects = 0;    // salient objects
  long regions = 0;    // all object regions
  long sift = 0;       // detected
  long sift_kept = 0;  // inside salient objects
};

double SiftAloneMs(SiftExtractor& sift, const cv::Mat& image) {
  const auto start = std::chrono::steady_clock::now();
  Result<SiftFeatures> f = sift.Extract(image);
  const auto end = std::chrono::steady_clock::now();
  if (!f.ok()) std::fprintf(stderr, "sift failed: %s\n", f.status().message().c_str());
  return std::chrono::duration<double, std::milli>(end - start).count();
}

int RunTimings(const BenchArgs& args) {
  Pipeline pipeline(args.pipeline.options);
  SiftExtractor sift_alone(args.pipeline.options.sift);
  std::map<std::string, std::vector<double>> stage;
  std::map<std::string, Totals> totals;
  for (const std::string& set : args.sets) {
    const std::vector<fs::path> images = Images(args.data, set);
    if (images.empty()) {
      std::fprintf(stderr, "no images for %s under %s\n", set.c_str(), args.data.c_str());
      return 1;
    }
    for (const fs::path& path : images) {
      Result<cv::Mat> image = DecodeImage(ReadBytes(path), args.pipeline.options.limits);
      if (!image.ok()) {
        std::fprintf(stderr, "%s: %s\n", path.c_str(), image.status().message().c_str());
        return 1;
      }
      for (int r = 0; r < args.repeat; ++r) {
        stage["sift_alone"].push_back(SiftAloneMs(sift_alone, *image));
        Result<SceneDescription> scene = pipeline.Describe(*image);
        if (!scene.ok()) {
          std::fprintf(stderr, "%s: %s\n", path.c_str(), scene.status().message().c_str());
          return 1;
        }
        const StageTimings& t = scene->timings;
        stage["resize"].push_back(t.resize_ms);
        stage["sift"].push_back(t.sift_ms);
        stage["superpixels"].push_back(t.superpixels_ms);
        stage["graph"].push_back(t.graph_ms);
        stage["sky_ground"].push_back(t.sky_ground_ms);
        stage["jigsaw"].push_back(t.jigsaw_ms);
        stage["saliency"].push_back(t.saliency_ms);
        stage["total"].push_back(t.total_ms);
        if (r > 0) continue;
        Totals& s = totals[set];
        s.objects += static_cast<long>(scene->salient_objects.size());
        for (const Region& region : scene->regions) s.regions += region.kind == RegionKind::kObject;
        s.sift += scene->sift_total;
        s.sift_kept += scene->sift_kept;
      }
    }
  }
  std::printf("per-stage median ms over %zu runs (single thread, 768x512):\n", stage["total"].size());
  for (const char* name : {"resize", "sift", "superpixels", "graph", "sky_ground", "jigsaw",
                           "saliency", "total", "sift_alone"}) {
    std::printf("  %-12s %8.1f\n", name, Median(stage[name]));
  }
  std::printf("ratio pipeline total / SIFT alone (medians): %.3f\n",
              Median(stage["total"]) / Median(stage["sift_alone"]));
  std::printf("\nstorage efficiency (Table 1):\n");
  std::printf("  %-16s %8s %8s %10s %12s %8s\n", "set", "regions", "salient", "SIFT", "SIFT kept", "kept");
  Totals all;
  for (const std::string& set : args.sets) {
    const Totals& s = totals[set];
    std::printf("  %-16s %8ld %8ld %10ld %12ld %7.1f%%\n", set.c_str(), s.regions, s.objects, s.sift,
                s.sift_kept, 100.0 * s.sift_kept / std::max(1L, s.sift));
    all.regions += s.regions;
    all.objects += s.objects;
    all.sift += s.sift;
    all.sift_kept += s.sift_kept;
  }
  std::printf("  %-16s %8ld %8ld %10ld %12ld %7.1f%%\n", "all", all.regions, all.objects, all.sift,
              all.sift_kept, 100.0 * all.sift_kept / std::max(1L, all.sift));
  return 0;
}

// The grouping of one image in one random-walk mode, on a shared graph.

Result<Grouping> GroupInMode(const PipelineOptions& options, RandomWalkGraphMode mode,
                             const SuperpixelGraph& graph, const SuperpixelSegmentation& seg,
                             const cv::Mat& cylinder, const SkyGround& sky_ground) {
  RandomWalkOptions rw = options.random_walk;
  rw.mode = mode;
  std::unique_ptr<RandomWalker> walker = MakeRandomWalker(rw, graph, seg, cylinder);
  return GroupSuperpixels(graph, sky_ground, *walker, options.jigsaw);
}

struct Agreement {
  long large = 0;              // large superpixels compared
  long same_decision = 0;      // decided directly in both, or undecided in both
  long adjacent_pairs = 0;     // adjacent superpixel pairs compared
  long same_grouping = 0;      // grouped together in both, or apart in both
};

void Compare(const SuperpixelGraph& graph, const Grouping& a, const Grouping& b, Agreement& out) {
  for (int v = 0; v < graph.size(); ++v) {
    const std::size_t i = static_cast<std::size_t>(v);
    if (a.large_decision[i] != 0) {
      ++out.large;
      out.same_decision += a.large_decision[i] == b.large_decision[i];
    }
    for (const Adjacency& adj : graph.neighbors[i]) {
      if (adj.node <= v) continue;
      const std::size_t j = static_cast<std::size_t>(adj.node);
      ++out.adjacent_pairs;
      out.same_grouping += (a.region_of[i] == a.region_of[j]) == (b.region_of[i] == b.region_of[j]);
    }
  }
}

int RunCompareModes(const BenchArgs& args) {
  const PipelineOptions& options = args.pipeline.options;
  SiftExtractor sift(options.sift);
  std::unique_ptr<SuperpixelSegmenter> segmenter = MakeSuperpixelSegmenter(options.superpixels);
  Agreement agreement;
  std::vector<double> superpixel_ms, lattice_ms;
  for (const std::string& set : args.sets) {
    for (const fs::path& path : Images(args.data, set)) {
      Result<cv::Mat> image = DecodeImage(ReadBytes(path), options.limits);
      if (!image.ok()) return 1;
      const int longer = std::max(image->cols, image->rows);
      const double scale = std::min(1.0, static_cast<double>(options.working_max_side) / longer);
      cv::Mat working;
      cv::resize(*image, working, cv::Size(), scale, scale, cv::INTER_AREA);
      const cv::Mat cylinder = BgrToCylinder(working);
      Result<SiftFeatures> features = sift.Extract(*image);
      Result<SuperpixelSegmentation> seg = segmenter->Segment(working);
      if (!features.ok() || !seg.ok()) return 1;
      const SuperpixelGraph graph =
          BuildSuperpixelGraph(*seg, cylinder, features->keypoints, image->size());
      const SkyGround sky_ground = DetectSkyGround(graph, options.sky_ground);
      auto t0 = std::chrono::steady_clock::now();
      Result<Grouping> a = GroupInMode(options, RandomWalkGraphMode::kSuperpixelGraph, graph, *seg,
                                       cylinder, sky_ground);
      auto t1 = std::chrono::steady_clock::now();
      Result<Grouping> b = GroupInMode(options, RandomWalkGraphMode::kPixelLattice, graph, *seg,
                                       cylinder, sky_ground);
      auto t2 = std::chrono::steady_clock::now();
      if (!a.ok() || !b.ok()) return 1;
      superpixel_ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
      lattice_ms.push_back(std::chrono::duration<double, std::milli>(t2 - t1).count());
      Compare(graph, *a, *b, agreement);
    }
  }
  std::printf("random-walk graph modes on the same superpixels (%zu images):\n", superpixel_ms.size());
  std::printf("  large superpixels with the same decision (direct/undecided): %ld of %ld (%.1f%%)\n",
              agreement.same_decision, agreement.large,
              100.0 * agreement.same_decision / std::max(1L, agreement.large));
  std::printf("  adjacent pairs grouped alike (together/apart):              %ld of %ld (%.1f%%)\n",
              agreement.same_grouping, agreement.adjacent_pairs,
              100.0 * agreement.same_grouping / std::max(1L, agreement.adjacent_pairs));
  std::printf("  median jigsaw ms: superpixel graph %.1f, pixel lattice %.1f\n", Median(superpixel_ms),
              Median(lattice_ms));
  return 0;
}

// Keypoints (by index) that a scene keeps inside its salient objects.
std::vector<bool> KeptKeypoints(const SceneDescription& scene, const SiftFeatures& features) {
  std::vector<bool> kept(features.keypoints.size(), false);
  std::map<std::pair<float, float>, std::vector<std::size_t>> by_position;
  for (std::size_t k = 0; k < features.keypoints.size(); ++k) {
    by_position[{features.keypoints[k].pt.x, features.keypoints[k].pt.y}].push_back(k);
  }
  for (const SalientObject& o : scene.salient_objects) {
    for (const cv::KeyPoint& kp : o.keypoints) {
      for (std::size_t k : by_position[{kp.pt.x, kp.pt.y}]) kept[k] = true;
    }
  }
  return kept;
}

// Whether a reduced working resolution keeps the result: the Jaccard index of
// the keypoints kept in salient objects at the reference side and at the
// configured one (SIFT always runs at full resolution, so the keypoints are
// the same set).
int RunCompareWorkingSide(const BenchArgs& args) {
  PipelineOptions reference_options = args.pipeline.options;
  reference_options.working_max_side = args.reference_side;
  // Felzenszwalb-Huttenlocher's k and min_size count pixels: scale them with
  // the area so both runs ask for superpixels of the same size in the scene.
  const double side_ratio =
      static_cast<double>(args.reference_side) / args.pipeline.options.working_max_side;
  reference_options.superpixels.fh_k *= static_cast<float>(side_ratio * side_ratio);
  reference_options.superpixels.fh_min_size =
      static_cast<int>(std::lround(reference_options.superpixels.fh_min_size * side_ratio * side_ratio));
  Pipeline reference(reference_options);
  Pipeline reduced(args.pipeline.options);
  SiftExtractor sift(args.pipeline.options.sift);
  long both = 0, either = 0, kept_reference = 0, kept_reduced = 0;
  long objects_reference = 0, objects_reduced = 0;
  for (const std::string& set : args.sets) {
    for (const fs::path& path : Images(args.data, set)) {
      Result<cv::Mat> image = DecodeImage(ReadBytes(path), args.pipeline.options.limits);
      if (!image.ok()) return 1;
      Result<SiftFeatures> features = sift.Extract(*image);
      Result<SceneDescription> a = reference.Describe(*image);
      Result<SceneDescription> b = reduced.Describe(*image);
      if (!features.ok() || !a.ok() || !b.ok()) return 1;
      const std::vector<bool> ka = KeptKeypoints(*a, *features);
      const std::vector<bool> kb = KeptKeypoints(*b, *features);
      for (std::size_t k = 0; k < ka.size(); ++k) {
        both += ka[k] && kb[k];
        either += ka[k] || kb[k];
        kept_reference += ka[k];
        kept_reduced += kb[k];
      }
      objects_reference += static_cast<long>(a->salient_objects.size());
      objects_reduced += static_cast<long>(b->salient_objects.size());
    }
  }
  std::printf("working side %d against %d:\n", args.pipeline.options.working_max_side,
              args.reference_side);
  std::printf("  salient objects %ld vs %ld, SIFT kept %ld vs %ld\n", objects_reduced,
              objects_reference, kept_reduced, kept_reference);
  std::printf("  kept-keypoint Jaccard index: %.3f\n", static_cast<double>(both) / std::max(1L, either));
  return 0;
}

}  // namespace
}  // namespace placerec

int main(int argc, char** argv) {
  placerec::BenchArgs args;
  args.data = placerec::bench::DefaultDataDir();
  CLI::App app{"Per-stage pipeline timings, SIFT storage efficiency and random-walk mode agreement"};
  app.add_option("--data", args.data, "shared data folder (default $PLACEREC_DATA or ../shared/data)");
  app.add_option("--sets", args.sets, "Strecha sets under strecha-768/")->capture_default_str();
  app.add_option("--repeat", args.repeat, "runs per image")->check(CLI::Range(1, 100));
  app.add_flag("--compare-modes", args.compare_modes,
               "compare the superpixel-graph and pixel-lattice grouping decisions");
  app.add_option("--reference-side", args.reference_side,
                 "compare the kept keypoints with a run at this working side (e.g. 768)");
  args.pipeline.Register(app);
  CLI11_PARSE(app, argc, argv);
  if (placerec::Status s = args.pipeline.Resolve(); !s.ok()) {
    std::fprintf(stderr, "%s\n", s.message().c_str());
    return 2;
  }
  if (args.compare_modes) return placerec::RunCompareModes(args);
  if (args.reference_side > 0) return placerec::RunCompareWorkingSide(args);
  return placerec::RunTimings(args);
}
