#include "core/places/sift_database.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <optional>
#include <string>
#include <unordered_set>
#include <utility>

#include <opencv2/flann.hpp>

namespace placerec {
namespace {

constexpr int kDescriptorColumns = 128;  // SIFT

// A stored frame. Its descriptors are rows of Impl::descriptors; which rows
// is only known through Impl::row_to_slot.
struct SceneSlot {
  SceneId id;
  RobotId robot;
  double capture_time = 0.0;
  int descriptor_count = 0;
};

// The approximate heap size of one node of OpenCV FLANN's kd-tree
// (kdtree_index.h: int divfeat, float divval, two child pointers).
constexpr std::size_t kKdNodeBytes = sizeof(int) + sizeof(float) + 2 * sizeof(void*);

// Shape and type only; empty matrices are valid everywhere (a frame may have
// no keypoints).
Status CheckDescriptors(const cv::Mat& descriptors, const char* what) {
  if (descriptors.empty()) return Status::Ok();
  if (descriptors.dims != 2 || descriptors.cols != kDescriptorColumns) {
    return InvalidArgumentError(std::string(what) + ": descriptors must have " +
                                std::to_string(kDescriptorColumns) + " columns, got " +
                                std::to_string(descriptors.cols));
  }
  if (descriptors.type() != CV_32FC1 && descriptors.type() != CV_8UC1) {
    return InvalidArgumentError(std::string(what) +
                                ": descriptors must be CV_32F or CV_8U with one channel, got " +
                                cv::typeToString(descriptors.type()));
  }
  // NaN or infinity would silently poison every distance FLANN computes.
  if (descriptors.type() == CV_32FC1 && !cv::checkRange(descriptors)) {
    return InvalidArgumentError(std::string(what) + ": descriptors hold a non-finite value");
  }
  return Status::Ok();
}

Status CheckFrame(const RobotId& robot, double capture_time, const char* what) {
  if (robot.value.empty()) return InvalidArgumentError(std::string(what) + ": robot id is empty");
  if (!std::isfinite(capture_time)) {
    return InvalidArgumentError(std::string(what) + ": capture time is not finite");
  }
  return Status::Ok();
}

// Continuous CV_32F rows, which is what the FLANN L2 index is built for;
// copies only when the input is not that already.
cv::Mat AsContinuousFloat(const cv::Mat& descriptors) {
  if (descriptors.type() == CV_32FC1 && descriptors.isContinuous()) return descriptors;
  cv::Mat converted;
  descriptors.convertTo(converted, CV_32F);  // a fresh matrix is continuous
  return converted;
}

}  // namespace

Status SiftDatabaseOptions::Validate() const {
  // Written as !(in range) so that NaN fails too.
  if (!(ratio > 0.0 && ratio <= 1.0)) return InvalidArgumentError("ratio must be in (0, 1]");
  if (neighbours < 2) return InvalidArgumentError("neighbours must be >= 2");
  if (kd_trees < 1) return InvalidArgumentError("kd_trees must be >= 1");
  if (checks < 1) return InvalidArgumentError("checks must be >= 1");
  if (!(min_matched_fraction >= 0.0 && min_matched_fraction <= 1.0)) {
    return InvalidArgumentError("min_matched_fraction must be in [0, 1]");
  }
  if (min_matches < 1) return InvalidArgumentError("min_matches must be >= 1");
  if (!(min_time_gap_s >= 0.0) || std::isinf(min_time_gap_s)) {
    return InvalidArgumentError("min_time_gap_s must be finite and >= 0");
  }
  if (max_results < 1) return InvalidArgumentError("max_results must be >= 1");
  return Status::Ok();
}

struct SiftDatabase::Impl {
  // What a ranking leaves out: same-robot scenes too close in time (Decide).
  struct Exclusion {
    RobotId robot;
    double capture_time = 0.0;
    double min_gap_s = 0.0;
  };

  explicit Impl(const SiftDatabaseOptions& o) : options(o) {}

  Status AddFrame(SceneId scene, const RobotId& robot, double capture_time, const cv::Mat& d);
  Result<std::vector<Loop>> Rank(const cv::Mat& query, const std::optional<Exclusion>& exclusion,
                                 int max_results);
  void EnsureIndex();
  std::vector<int> CountVotes(const cv::Mat& query);
  bool Excluded(const SceneSlot& slot, const std::optional<Exclusion>& exclusion) const;
  std::size_t MemoryBytes() const;

  SiftDatabaseOptions options;
  cv::Mat descriptors;            // CV_32F, every stored row, grown by push_back
  std::vector<int> row_to_slot;   // descriptors row -> index into slots
  std::vector<SceneSlot> slots;
  std::unordered_set<std::int64_t> ids;  // to refuse a scene stored twice
  cv::flann::Index index;
  bool index_dirty = true;        // rows were added since the last build
  int indexed_rows = 0;
};

Status SiftDatabase::Impl::AddFrame(SceneId scene, const RobotId& robot, double capture_time,
                                    const cv::Mat& d) {
  if (Status s = options.Validate(); !s.ok()) return s;
  if (scene.value <= 0) return InvalidArgumentError("Add: scene id must be positive");
  if (Status s = CheckFrame(robot, capture_time, "Add"); !s.ok()) return s;
  if (Status s = CheckDescriptors(d, "Add"); !s.ok()) return s;
  if (ids.count(scene.value) != 0) {
    return Status(StatusCode::kAlreadyExists,
                  "Add: scene " + std::to_string(scene.value) + " is already stored");
  }
  if (!d.empty()) {
    // push_back grows the capacity geometrically, so adding frame after
    // frame costs amortised O(rows) rather than a full copy each time.
    descriptors.push_back(AsContinuousFloat(d));
    row_to_slot.insert(row_to_slot.end(), static_cast<std::size_t>(d.rows),
                       static_cast<int>(slots.size()));
    index_dirty = true;
  }
  slots.push_back(SceneSlot{scene, robot, capture_time, d.rows});
  ids.insert(scene.value);
  return Status::Ok();
}

void SiftDatabase::Impl::EnsureIndex() {
  if (!index_dirty) return;
  // One index over all rows: FLANN's kd-trees cannot take rows
  // incrementally, and the matrix may have been reallocated by push_back.
  index.build(descriptors, cv::flann::KDTreeIndexParams(options.kd_trees));
  indexed_rows = descriptors.rows;
  index_dirty = false;
}

std::vector<int> SiftDatabase::Impl::CountVotes(const cv::Mat& query) {
  const int k = std::min(options.ratio_across_scenes ? options.neighbours : 2, descriptors.rows);
  cv::Mat indices, dists;
  index.knnSearch(query, indices, dists, k, cv::flann::SearchParams(options.checks));
  // FLANN's L2 is the squared distance (flann/dist.h omits the root), so
  // Lowe's d1 < ratio * d2 becomes d1^2 < ratio^2 * d2^2.
  const float ratio_sq = static_cast<float>(options.ratio * options.ratio);
  std::vector<int> votes(slots.size(), 0);
  for (int r = 0; r < indices.rows; ++r) {
    const int nearest = indices.at<int>(r, 0);
    // FLANN leaves -1 when it did not find enough neighbours.
    if (nearest < 0 || nearest >= indexed_rows) continue;
    const int slot = row_to_slot[static_cast<std::size_t>(nearest)];
    // The second neighbour: the next one, or with ratio_across_scenes the
    // nearest from another scene (the farthest found when all k share it).
    float second = -1.0f;
    for (int j = 1; j < k; ++j) {
      const int row = indices.at<int>(r, j);
      if (row < 0 || row >= indexed_rows) break;
      second = dists.at<float>(r, j);
      if (!options.ratio_across_scenes || row_to_slot[static_cast<std::size_t>(row)] != slot) break;
    }
    if (second >= 0.0f && dists.at<float>(r, 0) < ratio_sq * second) ++votes[static_cast<std::size_t>(slot)];
  }
  return votes;
}

bool SiftDatabase::Impl::Excluded(const SceneSlot& slot,
                                  const std::optional<Exclusion>& exclusion) const {
  return exclusion && slot.robot == exclusion->robot &&
         std::abs(exclusion->capture_time - slot.capture_time) < exclusion->min_gap_s;
}

Result<std::vector<Loop>> SiftDatabase::Impl::Rank(const cv::Mat& query,
                                                   const std::optional<Exclusion>& exclusion,
                                                   int max_results) {
  std::vector<Loop> loops;
  // k = 2 needs two stored rows; with fewer no ratio test is possible.
  if (query.empty() || descriptors.rows < 2) return loops;
  try {
    EnsureIndex();
    const std::vector<int> votes = CountVotes(AsContinuousFloat(query));
    for (std::size_t i = 0; i < slots.size(); ++i) {
      const double score = static_cast<double>(votes[i]) / query.rows;
      if (votes[i] < options.min_matches || score < options.min_matched_fraction) continue;
      if (Excluded(slots[i], exclusion)) continue;
      Loop loop;
      loop.scene = slots[i].id;
      loop.robot = slots[i].robot;
      loop.capture_time = slots[i].capture_time;
      loop.score = score;
      loops.push_back(std::move(loop));
    }
  } catch (const cv::Exception& e) {
    return InternalError(std::string("SiftDatabase: OpenCV failed: ") + e.what());
  }
  std::sort(loops.begin(), loops.end(), [](const Loop& a, const Loop& b) {
    if (a.score != b.score) return a.score > b.score;
    return a.scene < b.scene;
  });
  if (loops.size() > static_cast<std::size_t>(max_results)) loops.resize(static_cast<std::size_t>(max_results));
  return loops;
}

std::size_t SiftDatabase::Impl::MemoryBytes() const {
  const std::size_t rows = static_cast<std::size_t>(descriptors.rows);
  const std::size_t matrix = rows * descriptors.elemSize() * static_cast<std::size_t>(descriptors.cols);
  std::size_t index_bytes = 0;
  if (!index_dirty) {
    // cv::flann::Index keeps its own copy of the rows (features_clone in
    // miniflann.hpp), one shared permutation array, and per tree a node for
    // every leaf and every split (2 * rows nodes, leaves hold one row).
    index_bytes = matrix + rows * sizeof(int) +
                  rows * static_cast<std::size_t>(options.kd_trees) * 2 * kKdNodeBytes;
  }
  std::size_t scene_bytes = 0;
  for (const SceneSlot& s : slots) scene_bytes += sizeof(SceneSlot) + s.robot.value.capacity();
  scene_bytes += ids.size() * (sizeof(std::int64_t) + 2 * sizeof(void*));  // hash nodes
  return matrix + row_to_slot.capacity() * sizeof(int) + index_bytes + scene_bytes;
}

SiftDatabase::SiftDatabase(const SiftDatabaseOptions& options)
    : impl_(std::make_unique<Impl>(options)) {}

SiftDatabase::~SiftDatabase() = default;

Status SiftDatabase::Add(SceneId scene, const RobotId& robot, double capture_time,
                         const cv::Mat& descriptors) {
  try {
    return impl_->AddFrame(scene, robot, capture_time, descriptors);
  } catch (const cv::Exception& e) {
    return InternalError(std::string("SiftDatabase::Add: OpenCV failed: ") + e.what());
  }
}

Result<std::vector<Loop>> SiftDatabase::Decide(const cv::Mat& descriptors, const RobotId& robot,
                                               double capture_time) {
  if (Status s = impl_->options.Validate(); !s.ok()) return s;
  if (Status s = CheckFrame(robot, capture_time, "Decide"); !s.ok()) return s;
  if (Status s = CheckDescriptors(descriptors, "Decide"); !s.ok()) return s;
  const Impl::Exclusion exclusion{robot, capture_time, impl_->options.min_time_gap_s};
  return impl_->Rank(descriptors, exclusion, impl_->options.max_results);
}

Result<std::vector<Loop>> SiftDatabase::Query(const cv::Mat& descriptors, int max_results) {
  if (Status s = impl_->options.Validate(); !s.ok()) return s;
  if (max_results < 1) return InvalidArgumentError("Query: max_results must be >= 1");
  if (Status s = CheckDescriptors(descriptors, "Query"); !s.ok()) return s;
  return impl_->Rank(descriptors, std::nullopt, max_results);
}

std::size_t SiftDatabase::scenes() const { return impl_->slots.size(); }

std::size_t SiftDatabase::descriptors() const {
  return static_cast<std::size_t>(impl_->descriptors.rows);
}

std::size_t SiftDatabase::memory_bytes() const { return impl_->MemoryBytes(); }

}  // namespace placerec
