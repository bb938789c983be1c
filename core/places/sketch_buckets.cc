#include "core/places/sketch_buckets.h"

#include <algorithm>

namespace placerec {

SketchBuckets::SketchBuckets(int rows_per_band, int bands)
    : rows_per_band_(rows_per_band), tables_(static_cast<std::size_t>(bands)) {}

std::uint64_t SketchBuckets::KeyOf(std::span<const std::uint16_t> entries, int band) const {
  const std::size_t first = static_cast<std::size_t>(band * rows_per_band_);
  std::uint64_t key = 0;
  for (int r = 0; r < rows_per_band_; ++r) key = (key << 16) | entries[first + static_cast<std::size_t>(r)];
  return key;
}

void SketchBuckets::Insert(std::uint32_t slot, std::span<const std::uint16_t> entries, int sift_count) {
  for (int band = 0; band < bands(); ++band) {
    tables_[static_cast<std::size_t>(band)][KeyOf(entries, band)].push_back(Entry{slot, sift_count});
  }
  slot_limit_ = std::max<std::size_t>(slot_limit_, std::size_t{slot} + 1);
  ++size_;
}

bool SketchBuckets::Remove(std::uint32_t slot, std::span<const std::uint16_t> entries, int sift_count) {
  // Check every band first, so that wrong entries or a wrong count changes nothing.
  for (int band = 0; band < bands(); ++band) {
    const auto& table = tables_[static_cast<std::size_t>(band)];
    const auto bucket = table.find(KeyOf(entries, band));
    if (bucket == table.end() ||
        std::none_of(bucket->second.begin(), bucket->second.end(),
                     [&](const Entry& e) { return e.slot == slot && e.sift_count == sift_count; })) {
      return false;
    }
  }
  for (int band = 0; band < bands(); ++band) {
    auto& table = tables_[static_cast<std::size_t>(band)];
    const auto bucket = table.find(KeyOf(entries, band));
    Bucket& filed = bucket->second;
    const auto it = std::find_if(filed.begin(), filed.end(), [&](const Entry& e) { return e.slot == slot; });
    *it = filed.back();  // order within a bucket does not matter
    filed.pop_back();
    if (filed.empty()) table.erase(bucket);
  }
  --size_;
  return true;
}

std::vector<SketchBuckets::Candidate> SketchBuckets::Candidates(std::span<const std::uint16_t> query, int lo, int hi,
                                                                long* entries_read) const {
  // One counter a slot, per thread, zero between calls: counting the hits
  // in place costs a fraction of sorting them (at 100,000 scenes a query
  // object gets ~23,000 hits, 14,000 distinct landmarks, in the bench).
  thread_local std::vector<std::uint16_t> shared;
  if (shared.size() < slot_limit_) shared.resize(slot_limit_);
  std::vector<Candidate> candidates;
  long read = 0;
  for (int band = 0; band < bands(); ++band) {
    const auto& table = tables_[static_cast<std::size_t>(band)];
    const auto bucket = table.find(KeyOf(query, band));
    if (bucket == table.end()) continue;
    read += static_cast<long>(bucket->second.size());
    for (const Entry& e : bucket->second) {
      if (e.sift_count < lo || e.sift_count > hi) continue;
      if (shared[e.slot]++ == 0) candidates.push_back(Candidate{e.slot, 0});
    }
  }
  for (Candidate& c : candidates) {
    c.shared_bands = shared[c.slot];
    shared[c.slot] = 0;
  }
  if (entries_read != nullptr) *entries_read += read;
  return candidates;
}

std::size_t SketchBuckets::memory_bytes() const {
  // A node of std::unordered_map: key, bucket vector, next pointer and the
  // cached hash, plus its slot in the bucket array.
  constexpr std::size_t kNodeBytes = sizeof(std::uint64_t) + sizeof(Bucket) + 2 * sizeof(void*) + sizeof(void*);
  std::size_t bytes = 0;
  for (const auto& table : tables_) {
    bytes += table.bucket_count() * sizeof(void*) + table.size() * kNodeBytes;
    for (const auto& [key, entries] : table) bytes += entries.capacity() * sizeof(Entry);
  }
  return bytes;
}

}  // namespace placerec
