// Memory for the descriptors the place database keeps (Section III.B: only
// the salient objects' SIFT descriptors are stored, about a third of those
// detected, yet still most of the database's memory: 8.5 GB at 100,000
// scenes).
//
//   DescriptorArena arena(DescriptorArenaOptions{});
//   cv::Mat kept = arena.Copy(object.descriptors);  // valid while the arena lives
//
// Filling fresh memory costs one page fault per page. With 4 KB pages a
// rebuild of 100,000 scenes takes two million faults, which on a virtual
// machine cost 10-30 us each (this one: 337 MB/s of fresh memory, against
// 3.5-10 GB/s with 2 MB pages; README "Storage", "Figures"). So descriptors
// are copied into large chunks that ask for transparent huge pages, one
// fault per 2 MB. A scene the database forgets (retention, an operator's
// forget) gives its blocks back (Release): they are reused, best fit, by
// later copies, so a database held at a bounded size keeps a bounded arena.
// Chunks themselves are unmapped only with the arena (an oversized copy's
// chunk when it is released). Thread-safe: a rebuild fills it from its
// reading thread while the restoring thread uses it.
#pragma once

#include <cstddef>
#include <map>
#include <memory>
#include <mutex>
#include <vector>

#include <opencv2/core.hpp>

namespace placerec {

struct DescriptorArenaOptions {
  std::size_t chunk_bytes = std::size_t{64} << 20;  // one mapping; a larger copy gets a chunk of its own
  bool huge_pages = true;                           // madvise(MADV_HUGEPAGE) on each chunk (Linux)
};

// Memory that descriptors already lie in and may stay in, uncopied: a
// read-only mapping of the descriptor file storage/ keeps beside its
// database, whose pages the page cache holds already. `owner` keeps it
// valid (it unmaps when the last holder lets go).
struct ExternalDescriptorMemory {
  std::shared_ptr<const void> owner;
  const unsigned char* data = nullptr;
  std::size_t bytes = 0;
};

// Tells the kernel that `memory` is read at random from now on (madvise
// MADV_RANDOM): a fault then reads its own page only, not the read-around
// window of the device's readahead (8 MB on this machine's disk), which cost
// about 4 ms a fault and pushed other descriptors out of the page cache.
// Called once the rebuild, which reads the file in order, is done.
void AdviseRandomReads(const ExternalDescriptorMemory& memory);

class DescriptorArena {
 public:
  explicit DescriptorArena(const DescriptorArenaOptions& options);
  ~DescriptorArena();
  DescriptorArena(const DescriptorArena&) = delete;
  DescriptorArena& operator=(const DescriptorArena&) = delete;

  // A copy of a continuous or not matrix, in arena memory. The header does
  // not own its data: it stays valid until the arena is destroyed. Throws
  // std::bad_alloc when no memory can be mapped, as operator new does.
  cv::Mat Copy(const cv::Mat& source);

  // Descriptors in `memory` count as held from now on (Holds), so they are
  // never copied; the arena keeps `memory.owner` until it is destroyed.
  void Adopt(ExternalDescriptorMemory memory);

  // Whether the matrix's data lies in this arena: a Copy's result or adopted memory.
  bool Holds(const cv::Mat& m) const;

  // Asks the kernel to start reading, all at once, the pages of those
  // matrices that lie in adopted memory (madvise MADV_WILLNEED, neighbouring
  // pages merged into one request). A query's shortlisted landmarks and
  // candidate scenes lie at random in the descriptor file; once it outgrows
  // the page cache, the pages missing from it then arrive together instead
  // of one synchronous fault after another (issue 15, item 4; core/README.md).
  // Matrices in the arena's own chunks, anonymous and resident, are skipped.
  void ReadAhead(const std::vector<const cv::Mat*>& matrices) const;

  // Gives a Copy's block back for reuse; the matrix (and every header
  // sharing its data) must not be read afterwards. Adopted memory and
  // matrices the arena does not hold are left alone (false).
  bool Release(const cv::Mat& copy);

  std::size_t mapped_bytes() const;  // address space of all chunks
  std::size_t used_bytes() const;    // bytes handed out and not released, with alignment padding
  std::size_t free_bytes() const;    // released bytes waiting for reuse

 private:
  // One anonymous mapping, aligned to 2 MB so that huge pages can back all of it.
  class Chunk {
   public:
    Chunk(std::size_t bytes, bool huge_pages);
    ~Chunk();
    Chunk(Chunk&& other) noexcept;
    Chunk& operator=(Chunk&& other) noexcept;
    Chunk(const Chunk&) = delete;
    Chunk& operator=(const Chunk&) = delete;
    unsigned char* data() const { return data_; }
    std::size_t size() const { return size_; }

   private:
    unsigned char* data_ = nullptr;
    std::size_t size_ = 0;
  };

  struct Range {
    const unsigned char* start = nullptr;
    bool adopted = false;  // mapped by someone else: never released
  };

  unsigned char* Allocate(std::size_t bytes);  // mutex_ held
  unsigned char* TakeFree(std::size_t padded);  // a released block of at least `padded` bytes, or null; mutex_ held
  void AddFree(unsigned char* at, std::size_t bytes);  // merged with free neighbours of its chunk; mutex_ held
  void EraseFree(unsigned char* at, std::size_t bytes);  // mutex_ held
  const Range* RangeOf(const unsigned char* p, const unsigned char** end) const;  // mutex_ held

  const DescriptorArenaOptions options_;
  mutable std::mutex mutex_;
  std::vector<Chunk> chunks_;     // of chunk_bytes; the last one is being filled; guarded by mutex_
  std::vector<Chunk> oversized_;  // one per copy larger than chunk_bytes; guarded by mutex_
  std::vector<std::shared_ptr<const void>> adopted_;  // owners of adopted memory; guarded by mutex_
  std::map<const unsigned char*, Range> chunk_ends_;  // end -> start of every chunk and adopted range; guarded by mutex_
  std::map<unsigned char*, std::size_t> free_by_address_;    // released blocks; guarded by mutex_
  std::multimap<std::size_t, unsigned char*> free_by_size_;  // the same blocks, by size; guarded by mutex_
  std::size_t free_bytes_ = 0;    // guarded by mutex_
  std::size_t used_in_last_ = 0;  // guarded by mutex_
  std::size_t used_bytes_ = 0;    // guarded by mutex_
};

}  // namespace placerec
