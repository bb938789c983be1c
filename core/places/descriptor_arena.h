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
// fault per 2 MB. The database forgets nothing yet, so chunks are released
// only with the arena. Thread-safe: a rebuild fills it from its reading
// thread while the restoring thread uses it.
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

  std::size_t mapped_bytes() const;  // address space of all chunks
  std::size_t used_bytes() const;    // bytes handed out, with alignment padding

 private:
  // One anonymous mapping, aligned to 2 MB so that huge pages can back all of it.
  class Chunk {
   public:
    Chunk(std::size_t bytes, bool huge_pages);
    ~Chunk();
    Chunk(Chunk&& other) noexcept;
    Chunk& operator=(Chunk&&) = delete;
    Chunk(const Chunk&) = delete;
    Chunk& operator=(const Chunk&) = delete;
    unsigned char* data() const { return data_; }
    std::size_t size() const { return size_; }

   private:
    unsigned char* data_ = nullptr;
    std::size_t size_ = 0;
  };

  unsigned char* Allocate(std::size_t bytes);  // mutex_ held

  const DescriptorArenaOptions options_;
  mutable std::mutex mutex_;
  std::vector<Chunk> chunks_;     // of chunk_bytes; the last one is being filled; guarded by mutex_
  std::vector<Chunk> oversized_;  // one per copy larger than chunk_bytes; guarded by mutex_
  std::vector<std::shared_ptr<const void>> adopted_;  // owners of adopted memory; guarded by mutex_
  std::map<const unsigned char*, const unsigned char*> chunk_ends_;  // end -> start of every chunk and adopted range; guarded by mutex_
  std::size_t used_in_last_ = 0;  // guarded by mutex_
  std::size_t used_bytes_ = 0;    // guarded by mutex_
};

}  // namespace placerec
