#include "core/places/descriptor_arena.h"

#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <cstdint>
#include <new>
#include <utility>

namespace placerec {
namespace {

constexpr std::size_t kHugePage = std::size_t{2} << 20;  // x86-64's transparent huge page
constexpr std::size_t kAlignment = 64;                   // a cache line: rows are read with vector loads

std::size_t RoundUp(std::size_t n, std::size_t to) { return (n + to - 1) / to * to; }

std::size_t PageBytes() {
  static const std::size_t page = static_cast<std::size_t>(sysconf(_SC_PAGESIZE));
  return page;
}

// The pages [first, last) that `bytes` from `p` lie on, as addresses.
std::pair<std::uintptr_t, std::uintptr_t> PagesOf(const unsigned char* p, std::size_t bytes) {
  const auto start = reinterpret_cast<std::uintptr_t>(p);
  return {start / PageBytes() * PageBytes(), RoundUp(start + bytes, PageBytes())};
}

void Advise(std::uintptr_t first, std::uintptr_t last, int advice) {
  // Advice only: a kernel that refuses it reads the pages when they are touched.
  (void)madvise(reinterpret_cast<void*>(first), last - first, advice);
}

}  // namespace

DescriptorArena::Chunk::Chunk(std::size_t bytes, bool huge_pages) : size_(RoundUp(bytes, kHugePage)) {
  // Map one huge page more than asked and trim both ends, so that the chunk
  // starts on a 2 MB boundary whatever address the kernel picks.
  const std::size_t mapped = size_ + kHugePage;
  void* base = mmap(nullptr, mapped, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  if (base == MAP_FAILED) throw std::bad_alloc();
  const auto start = reinterpret_cast<std::uintptr_t>(base);
  const std::uintptr_t aligned = RoundUp(start, kHugePage);
  if (aligned > start) munmap(base, aligned - start);
  const std::size_t tail = mapped - (aligned - start) - size_;
  if (tail > 0) munmap(reinterpret_cast<void*>(aligned + size_), tail);
  data_ = reinterpret_cast<unsigned char*>(aligned);
#ifdef MADV_HUGEPAGE
  // Advice only: where huge pages are off, the chunk fills page by page.
  if (huge_pages) madvise(data_, size_, MADV_HUGEPAGE);
#else
  (void)huge_pages;
#endif
}

DescriptorArena::Chunk::~Chunk() {
  if (data_ != nullptr) munmap(data_, size_);
}

DescriptorArena::Chunk::Chunk(Chunk&& other) noexcept
    : data_(std::exchange(other.data_, nullptr)), size_(std::exchange(other.size_, 0)) {}

DescriptorArena::Chunk& DescriptorArena::Chunk::operator=(Chunk&& other) noexcept {
  std::swap(data_, other.data_);  // other unmaps what this held
  std::swap(size_, other.size_);
  return *this;
}

DescriptorArena::DescriptorArena(const DescriptorArenaOptions& options) : options_(options) {}

DescriptorArena::~DescriptorArena() = default;

unsigned char* DescriptorArena::Allocate(std::size_t bytes) {
  const std::size_t padded = RoundUp(bytes, kAlignment);
  used_bytes_ += padded;
  if (padded > options_.chunk_bytes) {
    // Apart from the chunk being filled, whose rest is still used.
    const Chunk& chunk = oversized_.emplace_back(padded, options_.huge_pages);
    chunk_ends_.emplace(chunk.data() + chunk.size(), Range{chunk.data(), false});
    return chunk.data();
  }
  if (unsigned char* reused = TakeFree(padded)) return reused;
  if (chunks_.empty() || used_in_last_ + padded > chunks_.back().size()) {
    const Chunk& chunk = chunks_.emplace_back(options_.chunk_bytes, options_.huge_pages);
    chunk_ends_.emplace(chunk.data() + chunk.size(), Range{chunk.data(), false});
    used_in_last_ = 0;
  }
  unsigned char* at = chunks_.back().data() + used_in_last_;
  used_in_last_ += padded;
  return at;
}

cv::Mat DescriptorArena::Copy(const cv::Mat& source) {
  if (source.empty()) return cv::Mat(source.rows, source.cols, source.type());
  const std::size_t row_bytes = static_cast<std::size_t>(source.cols) * source.elemSize();
  unsigned char* data = nullptr;
  {
    std::lock_guard lock(mutex_);
    data = Allocate(row_bytes * static_cast<std::size_t>(source.rows));
  }
  cv::Mat copy(source.rows, source.cols, source.type(), data);
  source.copyTo(copy);  // into the given buffer: the sizes and type match, so copyTo does not reallocate
  return copy;
}

// Best fit: the smallest released block that holds `padded` bytes; its
// rest stays released.
unsigned char* DescriptorArena::TakeFree(std::size_t padded) {
  const auto fit = free_by_size_.lower_bound(padded);
  if (fit == free_by_size_.end()) return nullptr;
  const std::size_t bytes = fit->first;
  unsigned char* at = fit->second;
  EraseFree(at, bytes);
  if (bytes > padded) AddFree(at + padded, bytes - padded);
  return at;
}

void DescriptorArena::EraseFree(unsigned char* at, std::size_t bytes) {
  free_by_address_.erase(at);
  const auto [first, last] = free_by_size_.equal_range(bytes);
  for (auto it = first; it != last; ++it) {
    if (it->second == at) {
      free_by_size_.erase(it);
      break;
    }
  }
  free_bytes_ -= bytes;
}

// Neighbouring released blocks merge, within one chunk only (two chunks
// may be neighbours in the address space, but a block never spans both).
void DescriptorArena::AddFree(unsigned char* at, std::size_t bytes) {
  const unsigned char* chunk_end = nullptr;
  const Range* range = RangeOf(at, &chunk_end);
  if (const auto next = free_by_address_.find(at + bytes);
      next != free_by_address_.end() && at + bytes < chunk_end) {
    const std::size_t next_bytes = next->second;
    EraseFree(next->first, next_bytes);
    bytes += next_bytes;
  }
  if (auto before = free_by_address_.lower_bound(at); before != free_by_address_.begin()) {
    --before;
    if (before->first + before->second == at && before->first >= range->start) {
      unsigned char* start = before->first;
      const std::size_t before_bytes = before->second;
      EraseFree(start, before_bytes);
      at = start;
      bytes += before_bytes;
    }
  }
  free_by_address_.emplace(at, bytes);
  free_by_size_.emplace(bytes, at);
  free_bytes_ += bytes;
}

const DescriptorArena::Range* DescriptorArena::RangeOf(const unsigned char* p, const unsigned char** end) const {
  const auto after = chunk_ends_.upper_bound(p);  // the first range ending beyond p
  if (after == chunk_ends_.end() || p < after->second.start) return nullptr;
  if (end != nullptr) *end = after->first;
  return &after->second;
}

bool DescriptorArena::Release(const cv::Mat& copy) {
  if (copy.empty()) return false;
  std::lock_guard lock(mutex_);
  const unsigned char* end = nullptr;
  const Range* range = RangeOf(copy.data, &end);
  if (range == nullptr || range->adopted) return false;
  const std::size_t padded = RoundUp(copy.total() * copy.elemSize(), kAlignment);
  used_bytes_ -= padded;
  const auto oversized = std::find_if(oversized_.begin(), oversized_.end(),
                                      [&](const Chunk& chunk) { return chunk.data() == copy.data; });
  if (oversized != oversized_.end()) {
    chunk_ends_.erase(end);
    oversized_.erase(oversized);
    return true;
  }
  AddFree(copy.data, padded);
  return true;
}

void DescriptorArena::Adopt(ExternalDescriptorMemory memory) {
  if (memory.data == nullptr || memory.bytes == 0) return;
  std::lock_guard lock(mutex_);
  chunk_ends_.emplace(memory.data + memory.bytes, Range{memory.data, true});
  adopted_.push_back(std::move(memory.owner));
}

void AdviseRandomReads(const ExternalDescriptorMemory& memory) {
  if (memory.data == nullptr || memory.bytes == 0) return;
  const auto [first, last] = PagesOf(memory.data, memory.bytes);
  Advise(first, last, MADV_RANDOM);
}

void DescriptorArena::ReadAhead(const std::vector<const cv::Mat*>& matrices) const {
  std::vector<std::pair<std::uintptr_t, std::uintptr_t>> pages;
  {
    std::lock_guard lock(mutex_);
    if (adopted_.empty()) return;
    for (const cv::Mat* m : matrices) {
      if (m->empty()) continue;
      const Range* range = RangeOf(m->data, nullptr);
      if (range != nullptr && range->adopted) pages.push_back(PagesOf(m->data, m->total() * m->elemSize()));
    }
  }
  std::sort(pages.begin(), pages.end());
  for (std::size_t i = 0; i < pages.size();) {
    auto [first, last] = pages[i];
    for (++i; i < pages.size() && pages[i].first <= last; ++i) last = std::max(last, pages[i].second);
    Advise(first, last, MADV_WILLNEED);
  }
}

bool DescriptorArena::Holds(const cv::Mat& m) const {
  if (m.empty()) return false;
  std::lock_guard lock(mutex_);
  return RangeOf(m.data, nullptr) != nullptr;
}

std::size_t DescriptorArena::mapped_bytes() const {
  std::lock_guard lock(mutex_);
  std::size_t bytes = 0;
  for (const Chunk& chunk : chunks_) bytes += chunk.size();
  for (const Chunk& chunk : oversized_) bytes += chunk.size();
  return bytes;
}

std::size_t DescriptorArena::used_bytes() const {
  std::lock_guard lock(mutex_);
  return used_bytes_;
}

std::size_t DescriptorArena::free_bytes() const {
  std::lock_guard lock(mutex_);
  return free_bytes_;
}

}  // namespace placerec
