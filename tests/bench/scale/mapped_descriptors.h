// The synthetic scenes' descriptors in a file mapping instead of anonymous
// memory, where a server's lie after a rebuild (storage's descriptor file,
// mapped read-only and shared by MapDescriptorFile, adopted by the place
// database): a sparse temporary file sized for every scene the run stores,
// mapped once, read-only, at that size (the bench grows one database, so it
// cannot remap as a rebuild does), its rows written with pwrite. The file is
// unlinked as soon as it is made: nothing is left behind, even on a crash.
//
//   auto file = MappedDescriptors::Create("/tmp", capacity);
//   db.AdoptDescriptorMemory((*file)->memory());
//   object.descriptors = *(*file)->Append(object.descriptors);  // a view of the mapping
#pragma once

#include <cstddef>
#include <memory>
#include <string>

#include <opencv2/core.hpp>

#include "core/places/descriptor_arena.h"
#include "core/status.h"

namespace placerec::bench::scale {

class MappedDescriptors {
 public:
  // A file of `capacity_bytes` under `dir`, mapped. UNAVAILABLE when the file
  // cannot be made or mapped.
  static Result<std::unique_ptr<MappedDescriptors>> Create(const std::string& dir, std::size_t capacity_bytes);
  ~MappedDescriptors();
  MappedDescriptors(const MappedDescriptors&) = delete;
  MappedDescriptors& operator=(const MappedDescriptors&) = delete;

  // `rows` (CV_8U, 128 columns) written at the end of the file; the result
  // is a header of the mapping, valid while memory()'s owner lives.
  // RESOURCE_EXHAUSTED past the capacity, UNAVAILABLE on a write error.
  Result<cv::Mat> Append(const cv::Mat& rows);

  // The whole mapping, to be adopted by the place database.
  ExternalDescriptorMemory memory() const;

  // Drops this process's page-table entries of the rows written so far
  // (madvise MADV_DONTNEED): the bytes stay in the file and the page cache,
  // and the next read maps them again. Keeps the resident set to what the
  // queries touch, as the kernel would under memory pressure.
  void ReleaseResidentPages() const;

  std::size_t written_bytes() const { return end_; }

 private:
  MappedDescriptors(int fd, std::shared_ptr<const void> mapping, std::size_t capacity);

  int fd_;
  std::shared_ptr<const void> mapping_;  // munmaps when the last holder lets go
  std::size_t capacity_;
  std::size_t end_ = 0;
};

}  // namespace placerec::bench::scale
