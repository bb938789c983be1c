// placerec segment IMAGE [--overlay OUT.png] [--json]: runs the core pipeline
// on one photo and reports what it found and how long each stage took.
#include <cstdio>
#include <fstream>
#include <iostream>
#include <iterator>
#include <memory>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "clients/commands.h"
#include "clients/json_writer.h"
#include "clients/overlay.h"
#include "core/flags/pipeline_flags.h"
#include "core/segmentation/pipeline.h"

namespace placerec::cli {
namespace {

struct SegmentArgs {
  std::string image;
  std::string overlay;
  bool json = false;
  PipelineFlags pipeline;
};

int CountRegions(const SceneDescription& scene, RegionKind kind) {
  int n = 0;
  for (const Region& r : scene.regions) n += r.kind == kind ? 1 : 0;
  return n;
}

void WriteTimings(JsonWriter& json, const StageTimings& t) {
  json.Key("timings_ms").BeginObject();
  json.Key("decode").Number(t.decode_ms).Key("resize").Number(t.resize_ms);
  json.Key("sift").Number(t.sift_ms).Key("superpixels").Number(t.superpixels_ms);
  json.Key("graph").Number(t.graph_ms).Key("sky_ground").Number(t.sky_ground_ms);
  json.Key("jigsaw").Number(t.jigsaw_ms).Key("saliency").Number(t.saliency_ms);
  json.Key("total").Number(t.total_ms);
  json.EndObject();
}

void PrintJson(const std::string& path, const SceneDescription& s) {
  JsonWriter json;
  json.BeginObject();
  json.Key("image").String(path);
  json.Key("width").Integer(s.image_size.width).Key("height").Integer(s.image_size.height);
  json.Key("sift_total").Integer(s.sift_total);
  json.Key("superpixels").Integer(s.superpixel_count);
  json.Key("regions").Integer(static_cast<long long>(s.regions.size()));
  json.Key("sky_regions").Integer(CountRegions(s, RegionKind::kSky));
  json.Key("ground_regions").Integer(CountRegions(s, RegionKind::kGround));
  json.Key("salient_objects").Integer(static_cast<long long>(s.salient_objects.size()));
  json.Key("sift_in_salient").Integer(s.sift_kept);
  json.Key("sift_kept_fraction").Number(s.sift_total > 0 ? double(s.sift_kept) / s.sift_total : 0.0);
  json.Key("jigsaw").BeginObject();
  json.Key("known_at_start").Integer(s.jigsaw.known_at_start).Key("large").Integer(s.jigsaw.large);
  json.Key("small").Integer(s.jigsaw.small).Key("tests").Integer(s.jigsaw.tests);
  json.Key("decided_directly").Integer(s.jigsaw.decided_directly);
  json.Key("undecided").Integer(s.jigsaw.undecided).Key("merged_pairs").Integer(s.jigsaw.merged_pairs);
  json.Key("small_assigned").Integer(s.jigsaw.small_assigned);
  json.Key("small_independent").Integer(s.jigsaw.small_independent);
  json.EndObject();
  WriteTimings(json, s.timings);
  json.EndObject();
  std::cout << json.str() << "\n";
}

void PrintText(const std::string& path, const SceneDescription& s) {
  const StageTimings& t = s.timings;
  std::printf("%s: %dx%d\n", path.c_str(), s.image_size.width, s.image_size.height);
  std::printf("  SIFT keypoints     %6d\n", s.sift_total);
  std::printf("  superpixels        %6d  (large %d, small %d, sky/ground %d)\n", s.superpixel_count,
              s.jigsaw.large, s.jigsaw.small, s.jigsaw.known_at_start);
  std::printf("  random-walk tests  %6d  (decided %d, undecided %d, merged pairs %d)\n",
              s.jigsaw.tests, s.jigsaw.decided_directly, s.jigsaw.undecided, s.jigsaw.merged_pairs);
  std::printf("  regions            %6zu  (sky %d, ground %d)\n", s.regions.size(),
              CountRegions(s, RegionKind::kSky), CountRegions(s, RegionKind::kGround));
  std::printf("  salient objects    %6zu\n", s.salient_objects.size());
  std::printf("  SIFT in salient    %6d  (%.1f%% of all)\n", s.sift_kept,
              s.sift_total > 0 ? 100.0 * s.sift_kept / s.sift_total : 0.0);
  std::printf("  time (ms): decode %.1f, resize %.1f, sift %.1f, superpixels %.1f, graph %.1f,\n"
              "             sky/ground %.1f, jigsaw %.1f, saliency %.1f, total %.1f\n",
              t.decode_ms, t.resize_ms, t.sift_ms, t.superpixels_ms, t.graph_ms, t.sky_ground_ms,
              t.jigsaw_ms, t.saliency_ms, t.total_ms);
}

int RunSegment(SegmentArgs& args) {
  if (Status s = args.pipeline.Resolve(); !s.ok()) {
    std::cerr << "placerec segment: " << s.message() << "\n";
    return kExitUsage;
  }
  std::ifstream in(args.image, std::ios::binary);
  if (!in) {
    std::cerr << "placerec segment: cannot read " << args.image << "\n";
    return kExitFailure;
  }
  const std::vector<std::uint8_t> bytes{std::istreambuf_iterator<char>(in), {}};
  Pipeline pipeline(args.pipeline.options);
  cv::Mat image;
  Result<SceneDescription> scene = pipeline.DescribeEncoded(bytes, &image);
  if (!scene.ok()) {
    std::cerr << "placerec segment: " << args.image << ": " << scene.status().message() << "\n";
    return kExitFailure;
  }
  if (args.json) {
    PrintJson(args.image, *scene);
  } else {
    PrintText(args.image, *scene);
  }
  if (!args.overlay.empty()) {
    try {
      if (!cv::imwrite(args.overlay, DrawSceneOverlay(image, *scene))) {
        std::cerr << "placerec segment: cannot write " << args.overlay << "\n";
        return kExitFailure;
      }
    } catch (const cv::Exception& e) {
      std::cerr << "placerec segment: cannot write " << args.overlay << ": " << e.what() << "\n";
      return kExitFailure;
    }
  }
  return kExitOk;
}

}  // namespace

void AddSegmentCommand(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<SegmentArgs>();
  CLI::App* command = app.add_subcommand(
      "segment", "Run the pipeline on one JPEG or PNG photo: counts and per-stage times");
  command->add_option("IMAGE", args->image, "the photo (JPEG or PNG)")->required();
  command->add_option("--overlay", args->overlay,
                      "write a PNG with regions, sky/ground and salient objects drawn (Fig. 1(a))");
  command->add_flag("--json", args->json, "print one JSON object instead of text");
  args->pipeline.Register(*command);
  command->callback([args, &exit_code] { exit_code = RunSegment(*args); });
}

}  // namespace placerec::cli
