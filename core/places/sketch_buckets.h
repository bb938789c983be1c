// LSH banding of the landmarks' MinHash sketches (landmark_index.h): the
// landmarks that share a band with a query, found without reading every
// landmark of the SIFT-count window.
//
//   SketchBuckets buckets(/*rows_per_band=*/2, /*bands=*/48);
//   buckets.Insert(slot, entries, object.sift_count());   // 96 MinHash entries
//   std::vector<SketchBuckets::Candidate> near = buckets.Candidates(query_entries, lo, hi);
//   buckets.Remove(slot, entries, object.sift_count());   // a landmark forgotten
//
// A landmark's MinHash entries (bands x rows_per_band of them) are cut into
// bands of rows_per_band consecutive entries; each band has one hash table
// from the band's entries to the landmarks holding exactly those entries.
// Two landmarks share a given band with probability about J^rows_per_band
// (J the Jaccard index of their code sets): one row a band finds every
// landmark with an equal entry (the scan's filter, exactly, when the entries
// are the 32 of the sketch), two rows a band keep the strongly overlapping
// ones while a chance pair of equal entries (about 1-2% an entry between
// unrelated objects) rarely fills a band, and more bands give a weak match
// more chances (1 - (1 - J^rows)^bands).
//
// Each bucket entry carries its landmark's SIFT count, so that Candidates
// keeps to the window of Section III.B ("for a query object containing 30
// SIFT features, most likely the matching object will be among those
// objects that contain 20~40 SIFT features") while reading only the
// buckets the query falls in. Thread-compatible: the caller serialises
// writers; Candidates is const and may run concurrently with itself (its
// scratch counters are per thread).
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <unordered_map>
#include <vector>

namespace placerec {

class SketchBuckets {
 public:
  // rows_per_band in [1, 4], bands >= 1 (checked by the landmark index's
  // options); every entries span below holds bands x rows_per_band entries.
  SketchBuckets(int rows_per_band, int bands);

  // Files `slot` under each band of `entries`. A slot must not be filed twice.
  void Insert(std::uint32_t slot, std::span<const std::uint16_t> entries, int sift_count);
  // Takes `slot` out of each band of `entries` (the same entries and count it
  // was filed with); false, changing nothing, when it was not filed.
  bool Remove(std::uint32_t slot, std::span<const std::uint16_t> entries, int sift_count);

  struct Candidate {
    std::uint32_t slot = 0;
    int shared_bands = 0;  // bands of the query's sketch the landmark holds too
    bool operator==(const Candidate&) const = default;
  };
  // Every filed slot whose SIFT count is in [lo, hi] and that shares at
  // least one band with `query`, once each, in no particular order.
  // `entries_read`, when given, gains the bucket entries looked at (the
  // cost of the search).
  std::vector<Candidate> Candidates(std::span<const std::uint16_t> query, int lo, int hi,
                                    long* entries_read = nullptr) const;

  int bands() const { return static_cast<int>(tables_.size()); }
  int rows_per_band() const { return rows_per_band_; }
  std::size_t size() const { return size_; }
  std::size_t memory_bytes() const;

 private:
  struct Entry {
    std::uint32_t slot = 0;
    std::int32_t sift_count = 0;
  };
  using Bucket = std::vector<Entry>;

  // The band's entries as one key, 16 bits an entry: two sketches share a
  // bucket exactly when the band's entries are equal.
  std::uint64_t KeyOf(std::span<const std::uint16_t> entries, int band) const;

  int rows_per_band_;
  std::vector<std::unordered_map<std::uint64_t, Bucket>> tables_;  // one per band
  std::size_t size_ = 0;
  std::size_t slot_limit_ = 0;  // 1 + the largest slot ever filed
};

}  // namespace placerec
