#include "core/places/landmark_index.h"

#include <algorithm>
#include <cmath>
#include <random>

namespace placerec {
namespace {

// The SIFT-count window of Fig. 2: [n(1 - w), n(1 + w)].
std::pair<int, int> CountWindow(int n, double w) {
  return {static_cast<int>(std::ceil(n * (1.0 - w) - 1e-9)),
          static_cast<int>(std::floor(n * (1.0 + w) + 1e-9))};
}

int EqualEntries(const MinHashSketch& a, const MinHashSketch& b) {
  int equal = 0;
  for (std::size_t k = 0; k < a.size(); ++k) equal += a[k] == b[k];
  return equal;
}

}  // namespace

Status LandmarkIndexOptions::Validate() const {
  if (count_window < 0.0 || count_window >= 1.0) {
    return InvalidArgumentError("count_window must be in [0, 1)");
  }
  if (codes_per_descriptor < 1 || codes_per_descriptor > 16) {
    return InvalidArgumentError("codes_per_descriptor must be in [1, 16]");
  }
  if (code_bits < 4 || code_bits > 24) return InvalidArgumentError("code_bits must be in [4, 24]");
  if (min_equal_entries < 1 || min_equal_entries > 32) {
    return InvalidArgumentError("min_equal_entries must be in [1, 32]");
  }
  if (max_verified < 1) return InvalidArgumentError("max_verified must be >= 1");
  if (band_rows < 1 || band_rows > 4) return InvalidArgumentError("band_rows must be in [1, 4]");
  if (band_sketches < 1 || band_sketches > 8) return InvalidArgumentError("band_sketches must be in [1, 8]");
  if ((band_sketches * kMinHashSize) % band_rows != 0) {
    return InvalidArgumentError("band_rows must divide the band entries (32 x band_sketches)");
  }
  return Status::Ok();
}

LandmarkIndex::LandmarkIndex(const LandmarkIndexOptions& options)
    : options_(options), coder_(options.codes_per_descriptor, options.code_bits) {
  // Fixed seed: the sketches, and so the answers, are the same in every
  // process, which the rebuild from storage relies on.
  std::mt19937_64 rng64(20091);
  for (std::uint64_t& m : sketch_multipliers_) m = rng64();
  if (options_.search != SketchSearch::kBuckets) return;
  band_multipliers_.resize(static_cast<std::size_t>(options_.band_sketches - 1));
  for (MinHashSeeds& seeds : band_multipliers_) {
    for (std::uint64_t& m : seeds) m = rng64();
  }
  buckets_.emplace(options_.band_rows, options_.band_sketches * kMinHashSize / options_.band_rows);
}

LandmarkIndex::Signature LandmarkIndex::SignatureOf(const cv::Mat& descriptors) const {
  // The (code slot, code) values of all descriptors.
  std::vector<std::uint32_t> codes;
  coder_.Append(descriptors, codes);
  Signature signature;
  signature.sketch = MinHash(codes, sketch_multipliers_);  // duplicates do not change a minimum: no need to sort them out
  if (!buckets_) return signature;
  signature.band_entries.assign(signature.sketch.begin(), signature.sketch.end());
  for (const MinHashSeeds& seeds : band_multipliers_) {
    const MinHashSketch more = MinHash(codes, seeds);
    signature.band_entries.insert(signature.band_entries.end(), more.begin(), more.end());
  }
  return signature;
}

std::uint32_t LandmarkIndex::NewSlot() {
  if (!free_slots_.empty()) {
    const std::uint32_t slot = free_slots_.back();
    free_slots_.pop_back();
    return slot;
  }
  landmarks_.emplace_back();
  return static_cast<std::uint32_t>(landmarks_.size() - 1);
}

// The descriptor matrix shares its bytes with the stored scene; the
// keypoints are left out: matching a landmark reads descriptors only.
void LandmarkIndex::File(std::uint32_t slot, const ObjectKey& representative, const StoredObject& object) {
  Landmark& landmark = landmarks_[slot];
  landmark.representative = representative;
  landmark.object = StoredObject{};
  landmark.object.descriptors = object.descriptors;
  const Signature signature = SignatureOf(object.descriptors);
  tree_.Insert(object.sift_count(), TreeEntry{slot, signature.sketch});
  if (buckets_) {
    if (sketches_.size() <= slot) sketches_.resize(slot + 1);
    sketches_[slot].entries = signature.sketch;
    buckets_->Insert(slot, signature.band_entries, object.sift_count());
  }
}

void LandmarkIndex::Unfile(std::uint32_t slot) {
  Landmark& landmark = landmarks_[slot];
  const int sift_count = landmark.object.sift_count();
  tree_.Remove(sift_count, TreeEntry{slot, {}});
  // Its band entries again, from the descriptors it was filed with (still the representative's).
  if (buckets_) buckets_->Remove(slot, SignatureOf(landmark.object.descriptors).band_entries, sift_count);
  landmark.object = StoredObject{};
}

void LandmarkIndex::AddSorted(Landmark& landmark, const ObjectKey& member) {
  const auto at = std::lower_bound(landmark.members.begin(), landmark.members.end(), member);
  if (at != landmark.members.end() && *at == member) return;
  landmark.members.insert(at, member);
  const auto pos = std::lower_bound(landmark.scenes.begin(), landmark.scenes.end(), member.scene);
  if (pos == landmark.scenes.end() || *pos != member.scene) landmark.scenes.insert(pos, member.scene);
}

void LandmarkIndex::FileNew(const LandmarkId& id, const ObjectKey& member, const StoredObject& object) {
  const std::uint32_t slot = NewSlot();
  Landmark& landmark = landmarks_[slot];
  landmark.id = id;
  landmark.members = {member};
  landmark.scenes = {member.scene};
  slot_of_.emplace(id, slot);
  File(slot, member, object);
}

void LandmarkIndex::Insert(const LandmarkId& id, const StoredObject& object) {
  const auto it = slot_of_.find(id);
  if (it == slot_of_.end()) {
    FileNew(id, id, object);
    return;
  }
  Landmark& landmark = landmarks_[it->second];
  AddSorted(landmark, id);
  if (landmark.representative != id) {  // filed anew after its founder was forgotten: the founder is back
    Unfile(it->second);
    File(it->second, id, object);
  }
}

void LandmarkIndex::AddMember(const LandmarkId& id, const ObjectKey& member, const StoredObject& object) {
  const auto it = slot_of_.find(id);
  if (it == slot_of_.end()) {
    FileNew(id, member, object);
    return;
  }
  Landmark& landmark = landmarks_[it->second];
  AddSorted(landmark, member);
  if (landmark.representative != id && member < landmark.representative) {
    Unfile(it->second);
    File(it->second, member, object);
  }
}

void LandmarkIndex::RemoveMember(const LandmarkId& id, const ObjectKey& member, const ObjectLookup& object_of) {
  const auto it = slot_of_.find(id);
  if (it == slot_of_.end()) return;
  const std::uint32_t slot = it->second;
  Landmark& landmark = landmarks_[slot];
  const auto at = std::lower_bound(landmark.members.begin(), landmark.members.end(), member);
  if (at == landmark.members.end() || *at != member) return;
  landmark.members.erase(at);
  const bool scene_kept = std::any_of(landmark.members.begin(), landmark.members.end(),
                                      [&](const ObjectKey& k) { return k.scene == member.scene; });
  if (!scene_kept) std::erase(landmark.scenes, member.scene);
  if (landmark.members.empty()) {
    Unfile(slot);
    landmark = Landmark{};
    slot_of_.erase(it);
    free_slots_.push_back(slot);
    return;
  }
  if (landmark.representative != member) return;
  const ObjectKey next = landmark.members.front();
  const StoredObject* object = object_of(next);
  Unfile(slot);
  File(slot, next, object != nullptr ? *object : StoredObject{});
}

const StoredObject* LandmarkIndex::Representative(const LandmarkId& id) const {
  const auto it = slot_of_.find(id);
  return it == slot_of_.end() ? nullptr : &landmarks_[it->second].object;
}

const std::vector<ObjectKey>& LandmarkIndex::MembersOf(const LandmarkId& id) const {
  static const std::vector<ObjectKey> kNone;
  const auto it = slot_of_.find(id);
  return it == slot_of_.end() ? kNone : landmarks_[it->second].members;
}

// Section III.B's search as the paper has it: every landmark of the
// SIFT-count window [lo, hi] is looked at (here by its sketch).
LandmarkIndex::Scored LandmarkIndex::ScanWindow(const Sketch& query, int lo, int hi, bool counted) const {
  Scored scored;
  long in_window = 0;
  tree_.ForEachInRange(lo, hi, [&](int, std::span<const TreeEntry> entries) {
    in_window += static_cast<long>(entries.size());
    for (const TreeEntry& entry : entries) {
      if (options_.exhaustive) {
        scored.push_back({0, entry.slot});
        continue;
      }
      const int equal = EqualEntries(entry.sketch, query);
      if (equal >= options_.min_equal_entries) scored.push_back({equal, entry.slot});
    }
  });
  if (counted) {
    window_objects_ += in_window;
    sketches_compared_ += in_window;
  }
  return scored;
}

// The same window, but only the landmarks sharing a band with the query are
// judged: the buckets keep to the window by each entry's SIFT count (the
// paper's "20~40 SIFT features" for a query of 30), so a query reads the
// buckets of its 32 x band_sketches / band_rows bands instead of the window. The range tree
// is only asked how many landmarks the window holds (one visit a distinct
// count, not a landmark).
LandmarkIndex::Scored LandmarkIndex::SearchBuckets(const Signature& query, int lo, int hi, bool counted) const {
  long entries_read = 0;
  const std::vector<SketchBuckets::Candidate> candidates =
      buckets_->Candidates(query.band_entries, lo, hi, &entries_read);
  const bool bands_are_entries = options_.band_rows == 1 && options_.band_sketches == 1;
  Scored scored;
  // Each candidate's sketch is a cache miss at scale (14,000 a query object
  // at 100,000 scenes in the bench): ask for it well before it is read.
  constexpr std::size_t kPrefetchAhead = 16;
  for (std::size_t i = 0; i < candidates.size(); ++i) {
    if (!bands_are_entries && i + kPrefetchAhead < candidates.size()) {
      __builtin_prefetch(&sketches_[candidates[i + kPrefetchAhead].slot]);
    }
    const SketchBuckets::Candidate& c = candidates[i];
    // With the sketch's own entries one a band, a shared band is an equal entry.
    const int equal = bands_are_entries ? c.shared_bands : EqualEntries(sketches_[c.slot].entries, query.sketch);
    if (equal >= options_.min_equal_entries) scored.push_back({equal, c.slot});
  }
  if (counted) {
    long in_window = 0;
    tree_.ForEachInRange(lo, hi, [&](int, std::span<const TreeEntry> entries) {
      in_window += static_cast<long>(entries.size());
    });
    window_objects_ += in_window;
    sketches_compared_ += static_cast<long>(candidates.size());
    bucket_entries_ += entries_read;
  }
  return scored;
}

// The landmarks of the window [lo, hi] worth verifying: most equal sketch
// entries first, at least min_equal_entries, at most max_verified (every
// one of the window when exhaustive).
std::vector<std::uint32_t> LandmarkIndex::Shortlist(const Signature& query, int lo, int hi, bool counted) const {
  Scored scored = buckets_ && !options_.exhaustive ? SearchBuckets(query, lo, hi, counted)
                                                   : ScanWindow(query.sketch, lo, hi, counted);
  if (!options_.exhaustive && scored.size() > static_cast<std::size_t>(options_.max_verified)) {
    std::partial_sort(scored.begin(), scored.begin() + options_.max_verified, scored.end(),
                      [&](const auto& a, const auto& b) {
                        return a.first > b.first ||
                               (a.first == b.first && landmarks_[a.second].id < landmarks_[b.second].id);
                      });
    scored.resize(static_cast<std::size_t>(options_.max_verified));
  }
  std::vector<std::uint32_t> slots;
  slots.reserve(scored.size());
  for (const auto& [equal, slot] : scored) slots.push_back(slot);
  return slots;
}

std::vector<std::uint32_t> LandmarkIndex::ShortlistOf(const StoredObject& query) const {
  ++queries_;
  if (query.sift_count() == 0) return {};
  const auto [lo, hi] = CountWindow(query.sift_count(), options_.count_window);
  std::vector<std::uint32_t> shortlist = Shortlist(SignatureOf(query.descriptors), lo, hi, /*counted=*/true);
  verified_ += static_cast<long>(shortlist.size());
  return shortlist;
}

std::vector<LandmarkMatch> LandmarkIndex::Verify(const StoredObject& query, const std::vector<std::uint32_t>& shortlist,
                                                 const ObjectMatchOptions& matching) const {
  std::vector<LandmarkMatch> matches;
  if (shortlist.empty()) return matches;
  const DescriptorRows query_rows = RowsOf(query.descriptors);  // once for every landmark verified
  for (const std::uint32_t slot : shortlist) {
    const Landmark& landmark = landmarks_[slot];
    if (const int n = ObjectCorrespondences(query_rows, RowsOf(landmark.object.descriptors), matching); n > 0) {
      matches.push_back(LandmarkMatch{landmark.id, n});
    }
  }
  std::sort(matches.begin(), matches.end(), [](const LandmarkMatch& a, const LandmarkMatch& b) {
    return a.correspondences > b.correspondences || (a.correspondences == b.correspondences && a.id < b.id);
  });
  return matches;
}

std::vector<LandmarkMatch> LandmarkIndex::FindAll(const StoredObject& query,
                                                  const ObjectMatchOptions& matching) const {
  return Verify(query, ShortlistOf(query), matching);
}

std::vector<std::vector<LandmarkMatch>> LandmarkIndex::FindAll(const std::vector<const StoredObject*>& queries,
                                                               const ObjectMatchOptions& matching,
                                                               const ReadAhead& read_ahead) const {
  std::vector<std::vector<std::uint32_t>> shortlists;
  std::vector<const cv::Mat*> descriptors;
  for (const StoredObject* query : queries) {
    shortlists.push_back(ShortlistOf(*query));
    for (const std::uint32_t slot : shortlists.back()) descriptors.push_back(&landmarks_[slot].object.descriptors);
  }
  if (read_ahead) read_ahead(descriptors);
  std::vector<std::vector<LandmarkMatch>> matches;
  for (std::size_t k = 0; k < queries.size(); ++k) matches.push_back(Verify(*queries[k], shortlists[k], matching));
  return matches;
}

std::optional<LandmarkMatch> LandmarkIndex::FindBest(const StoredObject& query,
                                                     const ObjectMatchOptions& matching) const {
  const std::vector<LandmarkMatch> matches = FindAll(query, matching);
  if (matches.empty()) return std::nullopt;
  return matches.front();
}

LandmarkIndex::Probe LandmarkIndex::Explain(const StoredObject& query, const LandmarkId& id) const {
  const auto it = slot_of_.find(id);
  if (it == slot_of_.end() || query.sift_count() == 0) return Probe::kUnknown;
  const auto [lo, hi] = CountWindow(query.sift_count(), options_.count_window);
  const int n = landmarks_[it->second].object.sift_count();
  if (n < lo || n > hi) return Probe::kOutsideWindow;
  const std::vector<std::uint32_t> shortlist = Shortlist(SignatureOf(query.descriptors), lo, hi, /*counted=*/false);
  return std::find(shortlist.begin(), shortlist.end(), it->second) == shortlist.end() ? Probe::kFiltered
                                                                                       : Probe::kShortlisted;
}

const std::vector<SceneId>& LandmarkIndex::ScenesOf(const LandmarkId& id) const {
  static const std::vector<SceneId> kNone;
  const auto it = slot_of_.find(id);
  return it == slot_of_.end() ? kNone : landmarks_[it->second].scenes;
}

std::size_t LandmarkIndex::memory_bytes() const {
  std::size_t bytes = landmarks_.capacity() * sizeof(Landmark);
  for (const Landmark& l : landmarks_) {
    // The descriptors are shared with the stored scene and counted there.
    bytes += l.members.capacity() * sizeof(ObjectKey) + l.scenes.capacity() * sizeof(SceneId);
  }
  return bytes + slot_of_.size() * (sizeof(ObjectKey) + sizeof(std::uint32_t) + 16) +
         tree_.size() * sizeof(TreeEntry) * 2 + sketches_.capacity() * sizeof(AlignedSketch) +
         (buckets_ ? buckets_->memory_bytes() : 0);
}

LandmarkIndex::ProbeCounts LandmarkIndex::probe_counts() const {
  return ProbeCounts{queries_.load(), window_objects_.load(), verified_.load(), sketches_compared_.load(),
                     bucket_entries_.load()};
}

}  // namespace placerec
