#include "server/convert.h"

#include <cmath>
#include <span>

#include "core/image_decode.h"

namespace placerec::server {
namespace {

constexpr std::size_t kMaxStatusMessage = 1024;
constexpr int kDefaultPageSize = 100;

}  // namespace

std::int64_t ToMicros(double seconds) { return std::llround(seconds * 1e6); }
double ToSeconds(std::int64_t micros) { return static_cast<double>(micros) * 1e-6; }

grpc::Status ToGrpcStatus(const Status& status) {
  if (status.ok()) return grpc::Status::OK;
  std::string message = status.message();
  if (message.size() > kMaxStatusMessage) message.resize(kMaxStatusMessage);
  return grpc::Status(static_cast<grpc::StatusCode>(status.code()), message);
}

void ToProto(const Loop& loop, std::int64_t loop_id, v1::LoopMatch* out) {
  out->set_scene_id(loop.scene.value);
  out->set_robot_id(loop.robot.value);
  out->set_capture_time_us(ToMicros(loop.capture_time));
  out->set_score(loop.score);
  out->set_inliers(loop.inliers);
  out->set_loop_id(loop_id);
  for (const ObjectPair& pair : loop.pairs) {
    v1::ObjectMatch* match = out->add_matches();
    match->set_query_object(pair.query);
    match->set_matched_object(pair.other);
    match->set_correspondences(pair.correspondences);
  }
}

void ToProto(const LoopRecord& record, v1::LoopEvent* out) {
  out->set_loop_id(record.id);
  out->set_scene_id(record.query_scene.value);
  out->set_robot_id(record.query_robot.value);
  out->set_capture_time_us(ToMicros(record.query_capture_time));
  out->set_found_time_us(ToMicros(record.found_time));
  ToProto(record.loop, record.id, out->mutable_matched());
}

void ToProto(const FrameCounts& counts, v1::FrameCounts* out) {
  out->set_sift_keypoints(counts.sift_keypoints);
  out->set_regions(counts.regions);
  out->set_salient_objects(counts.salient_objects);
  out->set_stored_descriptors(counts.stored_descriptors);
  out->set_index_objects(counts.index_objects);
}

void ToProto(const FrameTimings& timings, v1::StageTimings* out) {
  out->set_decode_ms(timings.stages.decode_ms);
  out->set_sift_ms(timings.stages.sift_ms);
  out->set_superpixels_ms(timings.stages.superpixels_ms);
  out->set_graph_ms(timings.stages.graph_ms);
  out->set_sky_ground_ms(timings.stages.sky_ground_ms);
  out->set_jigsaw_ms(timings.stages.jigsaw_ms);
  out->set_saliency_ms(timings.stages.saliency_ms);
  out->set_decide_ms(timings.decide_ms);
  out->set_store_ms(timings.store_ms);
  out->set_queue_ms(timings.queue_ms);
  out->set_total_ms(timings.total_ms);
}

void ToProto(const FrameOutcome& outcome, v1::SubmitImageResponse* out) {
  out->set_scene_id(outcome.scene.value);
  out->set_new_place(outcome.loops.empty());
  out->set_rehearsed(outcome.rehearsed);
  for (const LoopRecord& record : outcome.loops) ToProto(record.loop, record.id, out->add_loops());
  ToProto(outcome.counts, out->mutable_counts());
  ToProto(outcome.timings, out->mutable_timings());
}

void ToProto(const QueryOutcome& outcome, v1::QueryPlaceResponse* out) {
  for (const Loop& loop : outcome.candidates) ToProto(loop, 0, out->add_candidates());
  ToProto(outcome.counts, out->mutable_counts());
  ToProto(outcome.timings, out->mutable_timings());
}

void ToProto(const SceneDetails& scene, bool include_thumbnail, v1::GetSceneResponse* out) {
  const SceneSummary& s = scene.summary;
  out->set_scene_id(s.id.value);
  out->set_robot_id(s.robot.value);
  out->set_capture_time_us(ToMicros(s.capture_time));
  out->set_receive_time_us(ToMicros(s.receive_time));
  out->set_width(s.image_size.width);
  out->set_height(s.image_size.height);
  out->set_sift_keypoints(s.sift_total);
  out->set_stored_descriptors(s.stored_descriptors);
  out->set_weight(s.weight);
  out->set_last_seen_us(ToMicros(s.last_seen));
  for (const ObjectSummary& o : scene.objects) {
    v1::SceneObject* object = out->add_objects();
    object->set_index(o.index);
    v1::Box* box = object->mutable_box();
    box->set_x(o.bbox.x);
    box->set_y(o.bbox.y);
    box->set_width(o.bbox.width);
    box->set_height(o.bbox.height);
    object->set_area(o.area);
    object->set_saliency(o.saliency);
    object->set_sift_count(o.sift_count);
    object->set_index_object(o.index_object);
    if (o.landmark) {
      object->set_landmark_scene_id(o.landmark->scene.value);
      object->set_landmark_object(o.landmark->index);
    }
  }
  if (include_thumbnail) {
    out->set_thumbnail_jpeg(std::string(scene.thumbnail_jpeg.begin(), scene.thumbnail_jpeg.end()));
  }
}

void ToProto(const ServerStats& stats, v1::GetStatsResponse* out) {
  out->set_scenes(stats.counts.scenes);
  out->set_objects(stats.counts.objects);
  out->set_index_objects(stats.counts.index_objects);
  out->set_descriptors(stats.counts.descriptors);
  out->set_robots(stats.counts.robots);
  out->set_loops(stats.counts.loops);
  out->set_rehearsed_frames(stats.counts.rehearsals);
  out->set_landmarks(static_cast<std::int64_t>(stats.index.landmarks));
  out->set_index_memory_bytes(static_cast<std::int64_t>(stats.index.memory_bytes));
  out->set_database_bytes(stats.database_bytes());
  out->set_sqlite_memory_bytes(stats.sqlite_memory_bytes);
  out->set_uptime_s(stats.uptime_s);
  out->set_queued_frames(stats.frames_in_flight);
  out->set_worker_threads(stats.worker_threads);
  v1::Retention* retention = out->mutable_retention();
  retention->set_max_scenes(static_cast<std::int64_t>(stats.limits.max_scenes));
  retention->set_max_index_bytes(static_cast<std::int64_t>(stats.limits.max_index_bytes));
  retention->set_evicted_scenes(stats.retention.evicted_scenes);
  retention->set_evictions(stats.retention.evictions);
  retention->set_forgotten_scenes(stats.retention.forgotten_scenes);
  retention->set_deleted_loops(stats.retention.deleted_loops);
  retention->set_descriptor_free_bytes(stats.counts.descriptor_free_bytes);
}

SceneSelection ToSceneSelection(const v1::ForgetScenesRequest& request) {
  SceneSelection selection;
  if (!request.robot_id().empty()) selection.robot = RobotId{request.robot_id()};
  if (request.has_from_capture_time_us()) selection.from = ToSeconds(request.from_capture_time_us());
  if (request.has_until_capture_time_us()) selection.until = ToSeconds(request.until_capture_time_us());
  return selection;
}

void ToProto(const ScenesDeleted& deleted, v1::ForgetScenesResponse* out) {
  out->set_scenes(static_cast<std::int64_t>(deleted.scenes.size()));
  out->set_loops(static_cast<std::int64_t>(deleted.loops.size()));
  out->set_rehearsed_frames(deleted.rehearsals);
  out->set_descriptor_bytes(deleted.descriptor_bytes);
}

LoopFilter ToLoopFilter(const v1::ListLoopsRequest& request, std::int64_t after_id) {
  LoopFilter filter;
  if (!request.robot_id().empty()) filter.robot = RobotId{request.robot_id()};
  if (request.since_us() > 0) filter.since = ToSeconds(request.since_us());
  if (request.until_us() > 0) filter.until = ToSeconds(request.until_us());
  filter.after_id = after_id;
  filter.limit = request.page_size() > 0 ? request.page_size() : kDefaultPageSize;
  return filter;
}

}  // namespace placerec::server

namespace placerec::server {
namespace {

constexpr int kDescriptorBytes = 128;

v1::DescribedRegion::Kind ToProto(RegionKind kind) {
  switch (kind) {
    case RegionKind::kSky: return v1::DescribedRegion::KIND_SKY;
    case RegionKind::kGround: return v1::DescribedRegion::KIND_GROUND;
    case RegionKind::kObject: break;
  }
  return v1::DescribedRegion::KIND_OBJECT;
}

void ToProto(const cv::Rect& box, v1::Box* out) {
  out->set_x(box.x);
  out->set_y(box.y);
  out->set_width(box.width);
  out->set_height(box.height);
}

cv::Rect FromProto(const v1::Box& box) { return {box.x(), box.y(), box.width(), box.height()}; }

void ToProto(const StageTimings& t, v1::DescribeTimings* out) {
  out->set_decode_ms(t.decode_ms);
  out->set_resize_ms(t.resize_ms);
  out->set_sift_ms(t.sift_ms);
  out->set_superpixels_ms(t.superpixels_ms);
  out->set_graph_ms(t.graph_ms);
  out->set_sky_ground_ms(t.sky_ground_ms);
  out->set_jigsaw_ms(t.jigsaw_ms);
  out->set_saliency_ms(t.saliency_ms);
  out->set_total_ms(t.total_ms);
}

StageTimings FromProto(const v1::DescribeTimings& t) {
  return {t.decode_ms(), t.resize_ms(), t.sift_ms(),     t.superpixels_ms(), t.graph_ms(),
          t.sky_ground_ms(), t.jigsaw_ms(), t.saliency_ms(), t.total_ms()};
}

Status Malformed(const std::string& what) { return InvalidArgumentError("description: " + what); }

// The parallel arrays of the wire agree, so that building the scene from them is safe.
Status CheckWireShapes(const v1::DescribeResponse& r) {
  const std::size_t n = static_cast<std::size_t>(r.keypoint_x_size());
  if (static_cast<std::size_t>(r.keypoint_y_size()) != n ||
      static_cast<std::size_t>(r.object_of_keypoint_size()) != n) {
    return Malformed("keypoint_x, keypoint_y and object_of_keypoint differ in length");
  }
  if (r.descriptors().size() != n * kDescriptorBytes) return Malformed("descriptors are not 128 bytes a keypoint");
  for (const int o : r.object_of_keypoint()) {
    if (o < -1 || o >= r.objects_size()) return Malformed("a keypoint names object " + std::to_string(o));
  }
  for (const v1::DescribedRegion& region : r.regions()) {
    if (!v1::DescribedRegion::Kind_IsValid(region.kind())) return Malformed("a region of unknown kind");
  }
  return Status::Ok();
}

RegionKind FromProto(v1::DescribedRegion::Kind kind) {
  switch (kind) {
    case v1::DescribedRegion::KIND_SKY: return RegionKind::kSky;
    case v1::DescribedRegion::KIND_GROUND: return RegionKind::kGround;
    default: return RegionKind::kObject;
  }
}

void FillKeypoints(const v1::DescribeResponse& r, SceneDescription& scene) {
  const int n = r.keypoint_x_size();
  scene.keypoints.resize(static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k) scene.keypoints[static_cast<std::size_t>(k)].pt = {r.keypoint_x(k), r.keypoint_y(k)};
  const cv::Mat bytes(n, kDescriptorBytes, CV_8U, const_cast<char*>(r.descriptors().data()));
  bytes.convertTo(scene.descriptors, CV_32F);
  if (n == 0) scene.descriptors.create(0, kDescriptorBytes, CV_32F);
  scene.object_of_keypoint.assign(r.object_of_keypoint().begin(), r.object_of_keypoint().end());
  scene.sift_total = n;
}

void FillObjects(const v1::DescribeResponse& r, SceneDescription& scene) {
  for (const v1::DescribedRegion& region : r.regions()) {
    scene.regions.push_back(Region{FromProto(region.kind()), {}, region.area(), region.sift_count(),
                                   FromProto(region.box()), region.saliency(), region.salient()});
  }
  for (const v1::DescribedObject& o : r.objects()) {
    SalientObject& object = scene.salient_objects.emplace_back();
    object.region = o.region();
    object.bbox = FromProto(o.box());
    object.area = o.area();
    object.saliency = o.saliency();
    object.descriptors.create(0, kDescriptorBytes, CV_32F);
  }
  for (std::size_t k = 0; k < scene.keypoints.size(); ++k) {
    const int o = scene.object_of_keypoint[k];
    if (o < 0) continue;
    SalientObject& object = scene.salient_objects[static_cast<std::size_t>(o)];
    object.keypoints.push_back(scene.keypoints[k]);
    object.descriptors.push_back(scene.descriptors.row(static_cast<int>(k)));
    ++scene.sift_kept;
  }
}

Status CheckThumbnail(const std::string& jpeg, const ThumbnailOptions* asked) {
  if (jpeg.empty()) return Status::Ok();  // a frame is never refused for its thumbnail
  if (asked == nullptr) return Malformed("a thumbnail that was not asked for");
  const std::span<const std::uint8_t> bytes(reinterpret_cast<const std::uint8_t*>(jpeg.data()), jpeg.size());
  const Result<ImageHeader> header = ReadImageHeader(bytes);
  if (jpeg.size() > asked->max_bytes || !header.ok() || header->format != ImageFormat::kJpeg ||
      header->width > asked->max_side || header->height > asked->max_side) {
    return Malformed("the thumbnail is not a JPEG within " + std::to_string(asked->max_side) + " px and " +
                     std::to_string(asked->max_bytes) + " bytes");
  }
  return Status::Ok();
}

}  // namespace

void ToProto(const Extraction& extraction, v1::DescribeResponse* out) {
  const SceneDescription& scene = extraction.scene;
  out->set_width(scene.image_size.width);
  out->set_height(scene.image_size.height);
  out->mutable_keypoint_x()->Reserve(static_cast<int>(scene.keypoints.size()));
  out->mutable_keypoint_y()->Reserve(static_cast<int>(scene.keypoints.size()));
  for (const cv::KeyPoint& kp : scene.keypoints) {
    out->add_keypoint_x(kp.pt.x);
    out->add_keypoint_y(kp.pt.y);
  }
  cv::Mat bytes;
  scene.descriptors.convertTo(bytes, CV_8U);  // as the place database stores them
  if (!bytes.isContinuous()) bytes = bytes.clone();
  out->set_descriptors(reinterpret_cast<const char*>(bytes.data), bytes.total() * bytes.elemSize());
  out->mutable_object_of_keypoint()->Add(scene.object_of_keypoint.begin(), scene.object_of_keypoint.end());
  out->set_superpixels(scene.superpixel_count);
  for (const Region& region : scene.regions) {
    v1::DescribedRegion* r = out->add_regions();
    r->set_kind(ToProto(region.kind));
    r->set_area(region.area);
    r->set_sift_count(region.sift_count);
    ToProto(region.bbox, r->mutable_box());
    r->set_saliency(region.saliency);
    r->set_salient(region.salient);
  }
  for (const SalientObject& object : scene.salient_objects) {
    v1::DescribedObject* o = out->add_objects();
    o->set_region(object.region);
    ToProto(object.bbox, o->mutable_box());
    o->set_area(object.area);
    o->set_saliency(object.saliency);
  }
  ToProto(scene.timings, out->mutable_timings());
  out->set_thumbnail_jpeg(extraction.thumbnail.data(), extraction.thumbnail.size());
}

Result<Extraction> FromProto(const v1::DescribeResponse& response, const DescriptionLimits& limits) {
  if (Status s = CheckWireShapes(response); !s.ok()) return s;
  if (Status s = CheckThumbnail(response.thumbnail_jpeg(), limits.thumbnail); !s.ok()) return s;
  Extraction extraction;
  SceneDescription& scene = extraction.scene;
  scene.image_size = cv::Size(response.width(), response.height());
  scene.superpixel_count = response.superpixels();
  scene.timings = FromProto(response.timings());
  FillKeypoints(response, scene);
  FillObjects(response, scene);
  if (Status s = ValidateSceneDescription(scene, limits.max_side, limits.max_pixels); !s.ok()) return s;
  extraction.thumbnail.assign(response.thumbnail_jpeg().begin(), response.thumbnail_jpeg().end());
  return extraction;
}

}  // namespace placerec::server
