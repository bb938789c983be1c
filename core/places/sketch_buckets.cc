#include "core/places/sketch_buckets.h"

#include <algorithm>

namespace placerec {

SketchBuckets::SketchBuckets(int rows_per_band)
    : rows_per_band_(rows_per_band), tables_(static_cast<std::size_t>(kMinHashSize / rows_per_band)) {}

std::uint64_t SketchBuckets::KeyOf(const MinHashSketch& sketch, int band) const {
  const std::size_t first = static_cast<std::size_t>(band * rows_per_band_);
  std::uint64_t key = 0;
  for (int r = 0; r < rows_per_band_; ++r) key = (key << 16) | sketch[first + static_cast<std::size_t>(r)];
  return key;
}

void SketchBuckets::Insert(std::uint32_t slot, const MinHashSketch& sketch, int sift_count) {
  for (int band = 0; band < bands(); ++band) {
    tables_[static_cast<std::size_t>(band)][KeyOf(sketch, band)].push_back(Entry{slot, sift_count});
  }
  ++size_;
}

bool SketchBuckets::Remove(std::uint32_t slot, const MinHashSketch& sketch, int sift_count) {
  // Check every band first, so that a wrong sketch or count changes nothing.
  for (int band = 0; band < bands(); ++band) {
    const auto& table = tables_[static_cast<std::size_t>(band)];
    const auto bucket = table.find(KeyOf(sketch, band));
    if (bucket == table.end() ||
        std::none_of(bucket->second.begin(), bucket->second.end(),
                     [&](const Entry& e) { return e.slot == slot && e.sift_count == sift_count; })) {
      return false;
    }
  }
  for (int band = 0; band < bands(); ++band) {
    auto& table = tables_[static_cast<std::size_t>(band)];
    const auto bucket = table.find(KeyOf(sketch, band));
    Bucket& entries = bucket->second;
    const auto it = std::find_if(entries.begin(), entries.end(), [&](const Entry& e) { return e.slot == slot; });
    *it = entries.back();  // order within a bucket does not matter: Candidates sorts
    entries.pop_back();
    if (entries.empty()) table.erase(bucket);
  }
  --size_;
  return true;
}

std::vector<SketchBuckets::Candidate> SketchBuckets::Candidates(const MinHashSketch& query, int lo, int hi,
                                                                long* entries_read) const {
  std::vector<std::uint32_t> hits;  // one per (band, landmark) shared
  long read = 0;
  for (int band = 0; band < bands(); ++band) {
    const auto& table = tables_[static_cast<std::size_t>(band)];
    const auto bucket = table.find(KeyOf(query, band));
    if (bucket == table.end()) continue;
    read += static_cast<long>(bucket->second.size());
    for (const Entry& e : bucket->second) {
      if (e.sift_count >= lo && e.sift_count <= hi) hits.push_back(e.slot);
    }
  }
  if (entries_read != nullptr) *entries_read += read;
  std::sort(hits.begin(), hits.end());
  std::vector<Candidate> candidates;
  for (std::size_t i = 0; i < hits.size();) {
    std::size_t j = i;
    while (j < hits.size() && hits[j] == hits[i]) ++j;
    candidates.push_back(Candidate{hits[i], static_cast<int>(j - i)});
    i = j;
  }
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
