// The loop detectors `placerec eval` runs side by side on one sequence, each
// fed the same frames in capture order, each described once by the pipeline:
// ours (the place database), and the two baselines, sift-ransac (the plain
// SIFT loop detector a user would write with OpenCV: the peer to beat) and
// sift-db (the full-SIFT database of the paper's Fig. 6).
#pragma once

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include "core/evaluation.h"
#include "core/places/place_database.h"
#include "core/scene.h"
#include "core/sequence.h"
#include "core/places/sift_database.h"
#include "core/places/sift_ransac_detector.h"
#include "core/status.h"

namespace placerec::cli {

inline constexpr const char* kBaselineSiftDb = "sift-db";
inline constexpr const char* kBaselineSiftRansac = "sift-ransac";

// One detector's run over a sequence.
struct MethodRun {
  std::string name;
  bool has_objects = true;  // the baselines store frames, not objects
  std::vector<Detection> detections;  // the loops reported at the default threshold
  // Ours only: the loops that passed the geometric check and its inlier floor
  // but scored below --min-score, exactly those a lower --min-score would
  // report (without retention limits the decisions are the same either way:
  // hypotheses support the next frames as loops do). Never counted at the
  // default threshold; the precision-recall sweep counts them, so it sweeps
  // ours' score below its default as it sweeps sift-ransac's inlier count
  // down to that detector's floor.
  std::vector<Detection> below_threshold;
  long frames = 0;
  long scenes_stored = 0;
  long objects_detected = 0;
  long sift_detected = 0;
  long sift_stored = 0;
  std::size_t memory_bytes = 0;
  // Totals of the place database's step 3-5 counts (DecisionStats).
  long index_objects = 0;
  long landmark_matches = 0;
  long candidates = 0;
  long compared = 0;
  std::vector<double> describe_ms;  // per frame: image to what the detector takes
  std::vector<double> decide_ms;    // per frame: the detector's decision
};

// What ours reports of every loop frame for the recall ledger: the stage
// each of its true partners (sequence indices) was left at.
struct FrameTrace {
  int query_index = 0;
  std::vector<int> partners;
  std::vector<TraceStage> stages;  // one per partner
};

class Detector {
 public:
  virtual ~Detector() = default;
  // `scene` holds the frame's every keypoint and descriptor as well as its
  // salient objects; `partners` are the earlier frames it truly closes a
  // loop on (traced when the detector supports it and `trace` is given).
  virtual Status Frame(const SequenceFrame& frame, const SceneDescription& scene,
                       const std::vector<int>& partners, std::vector<FrameTrace>* trace) = 0;
  virtual MethodRun Finish() = 0;
};

std::unique_ptr<Detector> MakeOursDetector(const PlaceDatabaseOptions& options);
std::unique_ptr<Detector> MakeSiftDbDetector(const SiftDatabaseOptions& options);
std::unique_ptr<Detector> MakeSiftRansacDetector(const SiftRansacOptions& options);

}  // namespace placerec::cli
