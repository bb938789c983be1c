// The range tree of index objects (Section III.B, Fig. 2), with a compact
// signature per landmark so that a query does not compare its descriptors
// with every object of the SIFT-count window.
//
//   LandmarkIndex index(options);
//   index.Insert(id, object);                                // a new landmark, founded by object `id`
//   std::optional<LandmarkMatch> m = index.FindBest(query, matching);
//   index.AddMember(m->id, key, object_of_key);              // "s = s u c"
//   index.RemoveMember(m->id, key, object_of);               // a forgotten scene's object
//
// Each landmark keeps the descriptors of the object that founded it, its
// members (the index objects assigned to it) and the scenes they lie in.
// When the founder's scene is forgotten (retention, an operator's forget)
// the landmark lives on, represented by its smallest remaining member (by
// ObjectKey), and goes with its last member. The rule depends on the
// members only, not on the order events came in, so a rebuild that replays
// the stored assignments gives the same representatives. The range tree is
// keyed by the SIFT count: "for a
// query object containing 30 SIFT features, most likely the matching object
// will be among those objects that contain 20~40 SIFT features".
//
// Inside the window, each landmark is first judged by a 64-byte signature: a
// MinHash sketch of the set of short binary codes of its descriptors (each
// code bit compares two of the 128 SIFT bins, the same pairs for every
// descriptor, so descriptors that match mostly share their codes). Two
// objects with many corresponding descriptors share many codes, and the
// fraction of equal sketch entries estimates that overlap (the Jaccard
// index); unrelated objects share almost none. Comparing two sketches costs
// a few nanoseconds against ~20 microseconds for matching descriptors, and
// only the landmarks with the most equal entries are then verified with the
// ratio test. Ties in the shortlist go to the smaller landmark id, so the
// answers do not depend on the order landmarks were filed in.
//
// Which landmarks of the window have their sketch compared is the search
// option: the scan reads every sketch of the window (linear in the
// landmarks: at 100,000 scenes half of them), the buckets (sketch_buckets.h)
// read only the landmarks sharing a band of the query's sketch. Both then
// rank by equal entries the same way. Thread-compatible: the caller
// serialises writers.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <functional>
#include <optional>
#include <unordered_map>
#include <vector>

#include "core/place_types.h"
#include "core/places/descriptor_codes.h"
#include "core/places/min_hash.h"
#include "core/places/object_matcher.h"
#include "core/places/range_tree.h"
#include "core/places/sketch_buckets.h"
#include "core/status.h"

namespace placerec {

// How the landmarks of the SIFT-count window worth verifying are found.
enum class SketchSearch {
  kScan,     // every sketch of the window compared with the query's
  kBuckets,  // only the landmarks sharing a band of the query's sketch (LSH banding)
};

struct LandmarkIndexOptions {
  // The window is +-this fraction of the query's SIFT count. The paper's
  // example, 30 features -> 20..40, is 1/3; our objects' counts vary more
  // between views (segmentation boundaries move), and at 1/3 castle-P30's
  // loop (frames 28-29 back to 1-2) is not found. 0.7 closes it and gives
  // the best recall on tour with no false loop (README "Loop closing").
  double count_window = 0.7;
  // Codes per descriptor (each from its own set of bin pairs): more codes,
  // more chances for two matching descriptors to share one.
  int codes_per_descriptor = 4;
  // Bits per code: more bits, fewer chance collisions between unrelated
  // descriptors, but fewer shared codes between matching ones.
  int code_bits = 12;
  // Fewest equal sketch entries (of 32) for a landmark to be verified.
  int min_equal_entries = 2;
  // Landmarks verified with descriptors per query object, most equal entries first.
  int max_verified = 8;
  // Verify every landmark of the window instead (the exhaustive reference the
  // signature is measured against; slow at fleet scale).
  bool exhaustive = false;
  // The search inside the window (ignored when exhaustive). The scan: the
  // buckets make a matched query's search 2.1x cheaper at 100,000 scenes and
  // keep castle-P30's and tour's loop frames, but double the rebuild (13.3 s
  // against 6.25 s at 100,000 scenes, over the 10 s goal; core/README.md
  // "The search inside the window").
  SketchSearch search = SketchSearch::kScan;
  // Sketch entries a band with kBuckets: 1 to 4. One row finds exactly the
  // scan's landmarks (an equal entry is a shared band) but reads more bucket
  // entries than the window holds (543,000 against 483,000 at 100,000
  // scenes); two rows read 21x fewer.
  int band_rows = 2;
  // MinHash sketches of 32 entries the bands are cut from with kBuckets: the
  // first is the ranking sketch itself, the others come from further hash
  // functions and serve the bands only. Two rows a band from one sketch (16
  // bands) lose 2 of tour's 24 loop frames; from two (32 bands) none.
  int band_sketches = 2;

  Status Validate() const;
};

struct LandmarkMatch {
  LandmarkId id;
  int correspondences = 0;  // ratio-test matches with the landmark's descriptors
};

class LandmarkIndex {
 public:
  explicit LandmarkIndex(const LandmarkIndexOptions& options);

  // Files a new landmark founded by `object`, the object named `id` (its
  // descriptor matrix is shared, not copied). For an id already present the
  // founder joins it and represents it from now on.
  void Insert(const LandmarkId& id, const StoredObject& object);

  // Records that index object `member` (whose stored form is `object`)
  // belongs to the landmark: its scene is one the landmark was seen in ("s =
  // s u c"). A landmark not present (its founder and members were
  // forgotten) is filed anew, represented by `member`; one whose founder is
  // gone is represented by `member` when that is its smallest member now.
  void AddMember(const LandmarkId& id, const ObjectKey& member, const StoredObject& object);

  // Forgets a member. The landmark goes with its last member; when the
  // member represented it, the smallest remaining member does, its
  // descriptors given by object_of (which must know every remaining member).
  using ObjectLookup = std::function<const StoredObject*(const ObjectKey&)>;
  void RemoveMember(const LandmarkId& id, const ObjectKey& member, const ObjectLookup& object_of);

  // The object whose descriptors stand for the landmark (its founder while
  // that is stored), or null for an unknown id.
  const StoredObject* Representative(const LandmarkId& id) const;
  // The index objects of the landmark, ascending; empty for an unknown id.
  const std::vector<ObjectKey>& MembersOf(const LandmarkId& id) const;

  // The landmark in the count window of `query` with the most ratio-test
  // correspondences, if any passes `matching`'s thresholds.
  std::optional<LandmarkMatch> FindBest(const StoredObject& query,
                                        const ObjectMatchOptions& matching) const;

  // Every landmark of the shortlist that passes `matching`'s thresholds,
  // most correspondences first: the candidates a query object votes for.
  std::vector<LandmarkMatch> FindAll(const StoredObject& query, const ObjectMatchOptions& matching) const;

  // FindAll of each of `queries`, in their order. Every shortlist is made
  // first, and the shortlisted landmarks' descriptors are handed to
  // `read_ahead` before any is verified, so that the pages they lie on in a
  // mapped descriptor file can be asked for together (DescriptorArena::ReadAhead).
  using ReadAhead = std::function<void(const std::vector<const cv::Mat*>&)>;
  std::vector<std::vector<LandmarkMatch>> FindAll(const std::vector<const StoredObject*>& queries,
                                                  const ObjectMatchOptions& matching,
                                                  const ReadAhead& read_ahead) const;

  // How a search by `query` treats landmark `id`, for explaining a miss.
  enum class Probe { kUnknown, kOutsideWindow, kFiltered, kShortlisted };
  Probe Explain(const StoredObject& query, const LandmarkId& id) const;

  // The scenes a landmark was seen in, ascending; empty for an unknown id.
  const std::vector<SceneId>& ScenesOf(const LandmarkId& id) const;

  std::size_t size() const { return slot_of_.size(); }
  std::size_t memory_bytes() const;

  // Totals over all FindBest calls so far, for measuring the filter.
  struct ProbeCounts {
    long queries = 0;         // FindBest calls
    long window_objects = 0;  // landmarks in the count windows searched
    long verified = 0;        // landmarks compared descriptor by descriptor
    long sketches_compared = 0;  // landmarks whose sketch was judged (the scan: the window)
    long bucket_entries = 0;     // bucket entries read (kBuckets only)
  };
  ProbeCounts probe_counts() const;

 private:
  using Sketch = MinHashSketch;

  struct Landmark {
    LandmarkId id;
    ObjectKey representative;     // whose descriptors `object` holds: id while the founder is stored
    StoredObject object;          // the representative's descriptors only (shared, not copied)
    std::vector<ObjectKey> members;  // ascending
    std::vector<SceneId> scenes;  // ascending: the members' scenes
  };
  // What a range-tree leaf holds per landmark: the sketch sits in the leaf
  // itself so that scanning a window reads memory in order instead of
  // chasing every landmark (a cache miss each: measured 65 ns a landmark).
  struct TreeEntry {
    std::uint32_t slot = 0;
    Sketch sketch{};
    bool operator==(const TreeEntry& other) const { return slot == other.slot; }
  };

  std::uint32_t NewSlot();
  void FileNew(const LandmarkId& id, const ObjectKey& member, const StoredObject& object);  // a landmark of one member
  void File(std::uint32_t slot, const ObjectKey& representative, const StoredObject& object);  // into the tree
  void Unfile(std::uint32_t slot);                                                          // out of the tree
  static void AddSorted(Landmark& landmark, const ObjectKey& member);
  // What a search by an object, or filing it, needs of its descriptors: the
  // sketch, and with kBuckets the entries its bands are cut from.
  struct Signature {
    Sketch sketch{};
    std::vector<std::uint16_t> band_entries;  // band_sketches x 32; empty without buckets
  };
  Signature SignatureOf(const cv::Mat& descriptors) const;
  // `counted`: add to the probe counts (searches do, explanations do not).
  std::vector<std::uint32_t> Shortlist(const Signature& query, int lo, int hi, bool counted) const;
  // A search's two halves: the shortlist of `query`'s count window (counted), and its verification.
  std::vector<std::uint32_t> ShortlistOf(const StoredObject& query) const;
  std::vector<LandmarkMatch> Verify(const StoredObject& query, const std::vector<std::uint32_t>& shortlist,
                                    const ObjectMatchOptions& matching) const;
  // (equal entries, slot) of the window's landmarks that Shortlist ranks: every
  // one with at least min_equal_entries (0 each when exhaustive), found by
  // the scan or by the buckets.
  using Scored = std::vector<std::pair<int, std::uint32_t>>;
  Scored ScanWindow(const Sketch& query, int lo, int hi, bool counted) const;
  Scored SearchBuckets(const Signature& query, int lo, int hi, bool counted) const;

  LandmarkIndexOptions options_;
  DescriptorCoder coder_;                                            // the descriptors' binary codes
  MinHashSeeds sketch_multipliers_;                                  // the MinHash functions
  std::vector<MinHashSeeds> band_multipliers_;  // the further ones of the bands (band_sketches - 1)
  RangeTree<TreeEntry> tree_;  // SIFT count -> landmarks with their sketches
  std::optional<SketchBuckets> buckets_;  // with SketchSearch::kBuckets
  std::vector<Landmark> landmarks_;  // by slot
  std::vector<std::uint32_t> free_slots_;  // slots of removed landmarks, reused by Insert
  // A sketch on a cache line of its own: the buckets' candidates read one
  // each, in random order.
  struct alignas(64) AlignedSketch {
    Sketch entries{};
  };
  std::vector<AlignedSketch> sketches_;  // by slot, with kBuckets: its candidates are scored here
  std::unordered_map<ObjectKey, std::uint32_t, ObjectKeyHash> slot_of_;
  mutable std::atomic<long> queries_{0};
  mutable std::atomic<long> window_objects_{0};
  mutable std::atomic<long> verified_{0};
  mutable std::atomic<long> sketches_compared_{0};
  mutable std::atomic<long> bucket_entries_{0};
};

}  // namespace placerec
