#include "clients/eval_detectors.h"

#include <chrono>
#include <cstdint>
#include <unordered_map>

#include "clients/eval_inputs.h"

namespace placerec::cli {
namespace {

using Clock = std::chrono::steady_clock;

double MsSince(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

// Scene ids to sequence indices, and the detections a frame's loops make.
class FrameIndex {
 public:
  void Add(SceneId id, int index) {
    index_of_[id.value] = index;
    scene_of_[index] = id;
  }

  // A frame rehearsed into a scene stored for an earlier frame: the scene
  // stands for it, and detections onto the scene still name the earlier one.
  void AddRehearsed(SceneId into, int index) { scene_of_[index] = into; }

  Status Report(const SequenceFrame& frame, const std::vector<Loop>& loops, std::vector<Detection>& out) const {
    for (const Loop& loop : loops) {
      const auto m = index_of_.find(loop.scene.value);
      if (m == index_of_.end()) {
        return FrameError(frame, InternalError("loop with unknown scene " + std::to_string(loop.scene.value)));
      }
      out.push_back({frame.index, m->second, loop.score});
    }
    return Status::Ok();
  }

  std::vector<SceneId> ScenesOf(const std::vector<int>& indices) const {
    std::vector<SceneId> scenes;
    for (const int index : indices) {
      if (const auto it = scene_of_.find(index); it != scene_of_.end()) scenes.push_back(it->second);
    }
    return scenes;
  }

 private:
  std::unordered_map<std::int64_t, int> index_of_;  // scene id -> sequence index
  std::unordered_map<int, SceneId> scene_of_;       // sequence index -> scene id
};

class OursDetector : public Detector {
 public:
  explicit OursDetector(const PlaceDatabaseOptions& options) : database_(options) { run_.name = "ours"; }

  Status Frame(const SequenceFrame& frame, const SceneDescription& scene, const std::vector<int>& partners,
               std::vector<FrameTrace>* trace) override {
    run_.describe_ms.push_back(scene.timings.total_ms);
    DecisionTrace decision_trace;
    const bool traced = trace != nullptr && !partners.empty();
    if (traced) decision_trace.targets = frames_.ScenesOf(partners);
    const Clock::time_point start = Clock::now();
    Result<Decision> decision = database_.Decide(scene, frame.robot, frame.time, traced ? &decision_trace : nullptr);
    run_.decide_ms.push_back(MsSince(start));
    if (!decision.ok()) return FrameError(frame, decision.status());
    database_.Apply(*decision);
    database_.Remove(database_.SelectEvictions());  // --max-scenes/--max-index-bytes, as the server enforces them
    if (decision->rehearsal) {
      frames_.AddRehearsed(decision->rehearsal->into, frame.index);
    } else {
      frames_.Add(decision->scene.id, frame.index);
    }
    if (traced) trace->push_back(FrameTrace{frame.index, partners, decision_trace.stages});
    ++run_.frames;
    run_.objects_detected += static_cast<long>(scene.salient_objects.size());
    run_.sift_detected += scene.sift_total;
    run_.index_objects += decision->stats.index_objects;
    run_.landmark_matches += decision->stats.landmark_matches;
    run_.candidates += decision->stats.candidates;
    run_.compared += decision->stats.compared;
    if (Status s = frames_.Report(frame, ReportableHypotheses(*decision), run_.below_threshold); !s.ok()) return s;
    return frames_.Report(frame, decision->loops, run_.detections);
  }

  // The hypotheses that pass the inlier floor: a lower --min-score reports them.
  std::vector<Loop> ReportableHypotheses(const Decision& decision) const {
    std::vector<Loop> reportable;
    for (const Loop& loop : decision.hypotheses) {
      if (MeetsInlierFloor(loop, database_.options().geometry)) reportable.push_back(loop);
    }
    return reportable;
  }

  MethodRun Finish() override {
    const PlaceDatabaseStats stats = database_.stats();
    run_.scenes_stored = static_cast<long>(stats.scenes);
    run_.sift_stored = static_cast<long>(stats.descriptors);
    run_.memory_bytes = stats.memory_bytes;
    return std::move(run_);
  }

 private:
  PlaceDatabase database_;
  FrameIndex frames_;
  MethodRun run_;
};

// The baselines' time from bytes to descriptors: decoding and SIFT.
double BaselineDescribeMs(const SceneDescription& scene) { return scene.timings.decode_ms + scene.timings.sift_ms; }

SiftFeatures FeaturesOf(const SceneDescription& scene) { return SiftFeatures{scene.keypoints, scene.descriptors}; }

class SiftDbDetector : public Detector {
 public:
  explicit SiftDbDetector(const SiftDatabaseOptions& options) : database_(options) {
    run_.name = kBaselineSiftDb;
    run_.has_objects = false;
  }

  Status Frame(const SequenceFrame& frame, const SceneDescription& scene, const std::vector<int>&,
               std::vector<FrameTrace>*) override {
    run_.describe_ms.push_back(BaselineDescribeMs(scene));
    // Timed as a robot would see it: the lazy FLANN rebuild after the last
    // Add happens inside this call.
    const Clock::time_point start = Clock::now();
    Result<std::vector<Loop>> loops = database_.Decide(scene.descriptors, frame.robot, frame.time);
    run_.decide_ms.push_back(MsSince(start));
    if (!loops.ok()) return FrameError(frame, loops.status());
    if (Status s = frames_.Report(frame, *loops, run_.detections); !s.ok()) return s;
    const SceneId id{++run_.frames};
    if (Status s = database_.Add(id, frame.robot, frame.time, scene.descriptors); !s.ok()) {
      return FrameError(frame, s);
    }
    frames_.Add(id, frame.index);
    run_.sift_detected += scene.sift_total;
    return Status::Ok();
  }

  MethodRun Finish() override {
    run_.scenes_stored = static_cast<long>(database_.scenes());
    run_.sift_stored = static_cast<long>(database_.descriptors());
    run_.memory_bytes = database_.memory_bytes();
    return std::move(run_);
  }

 private:
  SiftDatabase database_;
  FrameIndex frames_;
  MethodRun run_;
};

class SiftRansacRunner : public Detector {
 public:
  explicit SiftRansacRunner(const SiftRansacOptions& options) : detector_(options) {
    run_.name = kBaselineSiftRansac;
    run_.has_objects = false;
  }

  Status Frame(const SequenceFrame& frame, const SceneDescription& scene, const std::vector<int>&,
               std::vector<FrameTrace>*) override {
    run_.describe_ms.push_back(BaselineDescribeMs(scene));
    const SiftFeatures features = FeaturesOf(scene);
    const Clock::time_point start = Clock::now();
    Result<std::optional<Loop>> loop = detector_.Decide(features, frame.robot, frame.time);
    run_.decide_ms.push_back(MsSince(start));
    if (!loop.ok()) return FrameError(frame, loop.status());
    if (*loop) {
      if (Status s = frames_.Report(frame, {**loop}, run_.detections); !s.ok()) return s;
    }
    const SceneId id{++run_.frames};
    if (Status s = detector_.Add(id, frame.robot, frame.time, features); !s.ok()) return FrameError(frame, s);
    frames_.Add(id, frame.index);
    run_.sift_detected += scene.sift_total;
    return Status::Ok();
  }

  MethodRun Finish() override {
    run_.scenes_stored = run_.frames;
    run_.sift_stored = static_cast<long>(detector_.descriptors());
    run_.memory_bytes = detector_.memory_bytes();
    return std::move(run_);
  }

 private:
  SiftRansacDetector detector_;
  FrameIndex frames_;
  MethodRun run_;
};

}  // namespace

std::unique_ptr<Detector> MakeOursDetector(const PlaceDatabaseOptions& options) {
  return std::make_unique<OursDetector>(options);
}

std::unique_ptr<Detector> MakeSiftDbDetector(const SiftDatabaseOptions& options) {
  return std::make_unique<SiftDbDetector>(options);
}

std::unique_ptr<Detector> MakeSiftRansacDetector(const SiftRansacOptions& options) {
  return std::make_unique<SiftRansacRunner>(options);
}

}  // namespace placerec::cli
