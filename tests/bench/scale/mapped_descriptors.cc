#include "tests/bench/scale/mapped_descriptors.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <vector>

namespace placerec::bench::scale {

Result<std::unique_ptr<MappedDescriptors>> MappedDescriptors::Create(const std::string& dir,
                                                                     std::size_t capacity_bytes) {
  std::string name = dir + "/placerec-bench-scale-descriptors-XXXXXX";
  std::vector<char> path(name.begin(), name.end());
  path.push_back('\0');
  const int fd = mkstemp(path.data());
  if (fd < 0) return Status(StatusCode::kUnavailable, "mkstemp under " + dir + ": " + std::strerror(errno));
  unlink(path.data());
  const std::size_t capacity = std::max<std::size_t>(capacity_bytes, 4096);
  if (ftruncate(fd, static_cast<off_t>(capacity)) != 0) {
    const std::string why = std::strerror(errno);
    close(fd);
    return Status(StatusCode::kUnavailable, "ftruncate: " + why);
  }
  void* data = mmap(nullptr, capacity, PROT_READ, MAP_SHARED, fd, 0);
  if (data == MAP_FAILED) {
    const std::string why = std::strerror(errno);
    close(fd);
    return Status(StatusCode::kUnavailable, "mmap: " + why);
  }
  std::shared_ptr<const void> mapping(data, [capacity](const void* p) { munmap(const_cast<void*>(p), capacity); });
  return std::unique_ptr<MappedDescriptors>(new MappedDescriptors(fd, std::move(mapping), capacity));
}

MappedDescriptors::MappedDescriptors(int fd, std::shared_ptr<const void> mapping, std::size_t capacity)
    : fd_(fd), mapping_(std::move(mapping)), capacity_(capacity) {}

MappedDescriptors::~MappedDescriptors() { close(fd_); }

Result<cv::Mat> MappedDescriptors::Append(const cv::Mat& rows) {
  const cv::Mat continuous = rows.isContinuous() ? rows : rows.clone();
  const std::size_t bytes = continuous.total() * continuous.elemSize();
  if (end_ + bytes > capacity_) return ResourceExhaustedError("the mapped descriptor file is full");
  std::size_t done = 0;
  while (done < bytes) {
    const ssize_t n = pwrite(fd_, continuous.data + done, bytes - done, static_cast<off_t>(end_ + done));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return Status(StatusCode::kUnavailable, std::string("pwrite: ") + std::strerror(errno));
    done += static_cast<std::size_t>(n);
  }
  const auto* base = static_cast<const unsigned char*>(mapping_.get());
  cv::Mat view(rows.rows, rows.cols, rows.type(), const_cast<unsigned char*>(base + end_));
  end_ += bytes;
  return view;
}

ExternalDescriptorMemory MappedDescriptors::memory() const {
  return ExternalDescriptorMemory{mapping_, static_cast<const unsigned char*>(mapping_.get()), capacity_};
}

void MappedDescriptors::ReleaseResidentPages() const {
  const std::size_t page = static_cast<std::size_t>(sysconf(_SC_PAGESIZE));
  const std::size_t length = (end_ + page - 1) / page * page;
  if (length > 0) madvise(const_cast<void*>(mapping_.get()), length, MADV_DONTNEED);
}

}  // namespace placerec::bench::scale
