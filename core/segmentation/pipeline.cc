#include "core/segmentation/pipeline.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "core/segmentation/color.h"
#include "core/segmentation/superpixel_graph.h"

namespace placerec {
namespace {

class Stopwatch {
 public:
  Stopwatch() : start_(std::chrono::steady_clock::now()) {}
  // Milliseconds since construction or the last Lap().
  double Lap() {
    const auto now = std::chrono::steady_clock::now();
    const double ms = std::chrono::duration<double, std::milli>(now - start_).count();
    start_ = now;
    return ms;
  }

 private:
  std::chrono::steady_clock::time_point start_;
};

cv::Size WorkingSize(cv::Size full, int max_side, bool enlarge_small) {
  const int longer = std::max(full.width, full.height);
  if (longer == max_side || (longer < max_side && !enlarge_small)) return full;
  const double scale = static_cast<double>(max_side) / longer;
  return cv::Size(std::max(1, static_cast<int>(std::lround(full.width * scale))),
                  std::max(1, static_cast<int>(std::lround(full.height * scale))));
}

// The outer contours of one region, traced on the working-resolution labels
// and scaled to full resolution.
std::vector<std::vector<cv::Point>> RegionContours(const cv::Mat& labels,
                                                   const std::vector<int>& region_of, int region,
                                                   cv::Size full) {
  cv::Mat mask(labels.size(), CV_8U);
  for (int y = 0; y < labels.rows; ++y) {
    const int* in = labels.ptr<int>(y);
    std::uint8_t* out = mask.ptr<std::uint8_t>(y);
    for (int x = 0; x < labels.cols; ++x) {
      out[x] = region_of[static_cast<std::size_t>(in[x])] == region ? 255 : 0;
    }
  }
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(mask, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
  const double sx = static_cast<double>(full.width) / labels.cols;
  const double sy = static_cast<double>(full.height) / labels.rows;
  for (auto& contour : contours) {
    for (cv::Point& p : contour) {
      p = cv::Point(static_cast<int>(std::lround(p.x * sx)), static_cast<int>(std::lround(p.y * sy)));
    }
  }
  return contours;
}

// Salient objects with the keypoints and descriptors inside them: the only
// SIFT descriptors a place database keeps (Section III.A).
// Fills scene.object_of_keypoint too: the query side of step 5 needs to
// know which of the frame's keypoints lie in which salient object.
std::vector<SalientObject> ExtractSalientObjects(SceneDescription& scene, const SuperpixelGraph& graph,
                                                 const SiftFeatures& features) {
  std::vector<int> object_of_region(scene.regions.size(), -1);
  std::vector<SalientObject> objects;
  for (std::size_t r = 0; r < scene.regions.size(); ++r) {
    const Region& region = scene.regions[r];
    if (!region.salient) continue;
    object_of_region[r] = static_cast<int>(objects.size());
    SalientObject& object = objects.emplace_back();
    object.region = static_cast<int>(r);
    object.bbox = region.bbox;
    object.area = region.area;
    object.saliency = region.saliency;
    object.contour = RegionContours(scene.superpixel_labels, scene.region_of, static_cast<int>(r),
                                    scene.image_size);
    object.keypoints.reserve(static_cast<std::size_t>(region.sift_count));
    object.descriptors.create(0, features.descriptors.cols, CV_32F);
  }
  scene.object_of_keypoint.assign(features.keypoints.size(), -1);
  for (std::size_t k = 0; k < features.keypoints.size(); ++k) {
    const int region = scene.region_of[static_cast<std::size_t>(graph.keypoint_node[k])];
    const int o = object_of_region[static_cast<std::size_t>(region)];
    scene.object_of_keypoint[k] = o;
    if (o < 0) continue;
    SalientObject& object = objects[static_cast<std::size_t>(o)];
    object.keypoints.push_back(features.keypoints[k]);
    object.descriptors.push_back(features.descriptors.row(static_cast<int>(k)));
  }
  return objects;
}

}  // namespace

Status PipelineOptions::Validate() const {
  for (const Status& s : {limits.Validate(), sift.Validate(), superpixels.Validate(),
                          sky_ground.Validate(), random_walk.Validate(), jigsaw.Validate(),
                          saliency.Validate()}) {
    if (!s.ok()) return s;
  }
  if (working_max_side < 32) return InvalidArgumentError("working_max_side must be >= 32");
  // Below SIFT's detection side the frame would be brought down only to be enlarged again.
  if (max_analysis_side < std::max(64, sift.min_detection_side)) {
    return InvalidArgumentError("max_analysis_side " + std::to_string(max_analysis_side) +
                                " is below 64 or the SIFT min detection side (" +
                                std::to_string(sift.min_detection_side) + ")");
  }
  if (max_analysis_pixels < std::int64_t{64} * 64) {
    return InvalidArgumentError("max_analysis_pixels must be >= 4096 (64x64)");
  }
  return Status::Ok();
}

Pipeline::Pipeline(const PipelineOptions& options)
    : options_(options), sift_(options.sift), segmenter_(MakeSuperpixelSegmenter(options.superpixels)) {}

Pipeline::~Pipeline() = default;

Result<SceneDescription> Pipeline::DescribeEncoded(std::span<const std::uint8_t> bytes,
                                                   cv::Mat* decoded) {
  Stopwatch watch;
  Result<cv::Mat> image =
      DecodeImageReduced(bytes, options_.limits, options_.max_analysis_side, options_.max_analysis_pixels);
  if (!image.ok()) return image.status();
  image = BringDown(*image);
  if (!image.ok()) return image.status();
  const double decode_ms = watch.Lap();
  Result<SceneDescription> scene = Describe(*image);
  if (!scene.ok()) return scene;
  scene->timings.decode_ms = decode_ms;
  scene->timings.total_ms += decode_ms;
  if (decoded != nullptr) *decoded = std::move(*image);
  return scene;
}

Result<cv::Mat> Pipeline::BringDown(const cv::Mat& bgr) const {
  const cv::Size bounded = BoundedSize(bgr.size(), options_.max_analysis_side, options_.max_analysis_pixels,
                                       options_.limits.min_side);
  if (bounded == bgr.size()) return bgr;
  cv::Mat small;
  try {
    cv::resize(bgr, small, bounded, 0, 0, cv::INTER_AREA);
  } catch (const cv::Exception& e) {
    return InternalError(std::string("bringing the frame down failed: ") + e.what());
  }
  return small;
}

Result<SceneDescription> Pipeline::Describe(const cv::Mat& bgr) {
  if (bgr.empty() || bgr.type() != CV_8UC3) {
    return InvalidArgumentError("the pipeline takes a non-empty 8-bit BGR image");
  }
  if (std::min(bgr.cols, bgr.rows) < options_.limits.min_side) {
    return InvalidArgumentError("image is " + std::to_string(bgr.cols) + "x" +
                                std::to_string(bgr.rows) + ", below the minimum side of " +
                                std::to_string(options_.limits.min_side));
  }
  Result<cv::Mat> analysed = BringDown(bgr);
  if (!analysed.ok()) return analysed.status();
  return DescribeAnalysed(*analysed);
}

Result<SceneDescription> Pipeline::DescribeAnalysed(const cv::Mat& bgr) {
  Stopwatch total;
  Stopwatch watch;
  SceneDescription scene;
  scene.image_size = bgr.size();
  StageTimings& t = scene.timings;

  cv::Mat cylinder;
  try {
    const cv::Size working = WorkingSize(bgr.size(), options_.working_max_side, options_.enlarge_small);
    cv::resize(bgr, working_, working, 0, 0, working.width > bgr.cols ? cv::INTER_LINEAR : cv::INTER_AREA);
    cylinder = BgrToCylinder(working_);
  } catch (const cv::Exception& e) {
    return InternalError(std::string("resizing failed: ") + e.what());
  }
  t.resize_ms = watch.Lap();

  Result<SiftFeatures> features = sift_.Extract(bgr);
  if (!features.ok()) return features.status();
  t.sift_ms = watch.Lap();

  Result<SuperpixelSegmentation> segmentation = segmenter_->Segment(working_);
  if (!segmentation.ok()) return segmentation.status();
  t.superpixels_ms = watch.Lap();

  const SuperpixelGraph graph =
      BuildSuperpixelGraph(*segmentation, cylinder, features->keypoints, bgr.size());
  t.graph_ms = watch.Lap();

  const SkyGround sky_ground = DetectSkyGround(graph, options_.sky_ground);
  t.sky_ground_ms = watch.Lap();

  std::unique_ptr<RandomWalker> walker =
      MakeRandomWalker(options_.random_walk, graph, *segmentation, cylinder);
  Result<Grouping> grouping = GroupSuperpixels(graph, sky_ground, *walker, options_.jigsaw);
  if (!grouping.ok()) return grouping.status();
  t.jigsaw_ms = watch.Lap();

  scene.regions = MeasureRegions(graph, *grouping, options_.saliency);
  scene.region_of = std::move(grouping->region_of);
  scene.superpixel_labels = std::move(segmentation->labels);
  scene.superpixel_count = graph.size();
  scene.jigsaw = grouping->stats;
  try {
    scene.salient_objects = ExtractSalientObjects(scene, graph, *features);
  } catch (const cv::Exception& e) {
    return InternalError(std::string("salient object extraction failed: ") + e.what());
  }
  scene.sift_total = static_cast<int>(features->keypoints.size());
  for (const SalientObject& o : scene.salient_objects) {
    scene.sift_kept += static_cast<int>(o.keypoints.size());
  }
  scene.keypoints = std::move(features->keypoints);
  scene.descriptors = std::move(features->descriptors);
  t.saliency_ms = watch.Lap();
  t.total_ms = total.Lap();
  return scene;
}

}  // namespace placerec
