#include "storage/descriptor_file.h"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <limits>
#include <random>
#include <utility>

#include <spdlog/spdlog.h>

#include "storage/blob_codec.h"
#include "storage/no_room.h"

namespace placerec::storage {
namespace {

constexpr char kMagic[] = "placerec descriptor file";  // and its NUL, at the start of the header
constexpr std::uint32_t kFormatVersion = 1;
constexpr std::size_t kMagicBytes = 32;
constexpr std::size_t kVersionAt = 32;
constexpr std::size_t kRowBytesAt = 36;
constexpr std::size_t kFileIdAt = 40;
static_assert(sizeof kMagic <= kMagicBytes);

using Header = std::array<unsigned char, kDescriptorFileHeaderBytes>;

std::string ErrnoText(int err) { return std::string(std::strerror(err)) + " (errno " + std::to_string(err) + ")"; }

// A failed write or sync: "no room" is RESOURCE_EXHAUSTED, as SqliteStatus says it for the database.
Status WriteError(const std::string& path, const char* what, int err) {
  const std::string context = "descriptor file " + path + ": " + what + ": " + ErrnoText(err);
  if (IsNoRoom(err)) return NoRoomError(err, context);
  return Status(StatusCode::kUnavailable, "I/O error: " + context);
}

Status Refused(StatusCode code, const std::string& path, const std::string& why) {
  return Status(code, "descriptor file " + path + ": " + why + "; refusing to open the database, the file is left untouched");
}

Header MakeHeader(std::int64_t file_id) {
  Header header{};
  std::memcpy(header.data(), kMagic, sizeof kMagic);
  const std::uint32_t row_bytes = kDescriptorBytes;
  std::memcpy(header.data() + kVersionAt, &kFormatVersion, sizeof kFormatVersion);
  std::memcpy(header.data() + kRowBytesAt, &row_bytes, sizeof row_bytes);
  std::memcpy(header.data() + kFileIdAt, &file_id, sizeof file_id);
  return header;
}

// The id in a header, or 0 when the header is not one of ours in this format.
std::int64_t FileIdOf(const Header& header) {
  std::uint32_t version = 0;
  std::uint32_t row_bytes = 0;
  std::int64_t file_id = 0;
  std::memcpy(&version, header.data() + kVersionAt, sizeof version);
  std::memcpy(&row_bytes, header.data() + kRowBytesAt, sizeof row_bytes);
  std::memcpy(&file_id, header.data() + kFileIdAt, sizeof file_id);
  if (std::memcmp(header.data(), kMagic, sizeof kMagic) != 0 || version != kFormatVersion ||
      row_bytes != static_cast<std::uint32_t>(kDescriptorBytes) || file_id <= 0) {
    return 0;
  }
  return file_id;
}

// Reads the header of an open file; false when it is shorter than one.
bool ReadHeader(int fd, Header& header) {
  return pread(fd, header.data(), header.size(), 0) == static_cast<ssize_t>(header.size());
}

std::int64_t NewFileId() {
  std::random_device entropy;
  const std::uint64_t bits = (static_cast<std::uint64_t>(entropy()) << 32) ^ entropy();
  const auto id = static_cast<std::int64_t>(bits & static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max()));
  return id == 0 ? 1 : id;
}

// Writes all of `bytes` at `offset`, through short writes; 0 or the errno.
int WriteAll(int fd, const unsigned char* bytes, std::size_t size, std::int64_t offset) {
  while (size > 0) {
    const ssize_t n = pwrite(fd, bytes, size, offset);
    if (n < 0) {
      if (errno == EINTR) continue;
      return errno;
    }
    bytes += n;
    size -= static_cast<std::size_t>(n);
    offset += n;
  }
  return 0;
}

Status SyncFolderOf(const std::string& path) {
  const std::string folder = std::filesystem::path(path).parent_path().string();
  UniqueFd dir(open(folder.empty() ? "." : folder.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC));
  if (dir.get() < 0 || fsync(dir.get()) != 0) return WriteError(path, "fsync of its folder", errno);
  return Status::Ok();
}

// One store at a time may write a database: another process's open would
// cut off this one's uncommitted appends, and two writers would append at
// the same offset. The lock goes with the descriptor, so the kernel drops
// it when the holder dies (SIGKILL included).
Status LockExclusively(int fd, const std::string& path) {
  if (flock(fd, LOCK_EX | LOCK_NB) == 0) return Status::Ok();
  if (errno == EWOULDBLOCK) {
    return Status(StatusCode::kFailedPrecondition,
                  "descriptor file " + path +
                      " is locked: another process (another placerec-server?) has this database open for writing");
  }
  return Status(StatusCode::kUnavailable, "descriptor file " + path + ": flock: " + ErrnoText(errno));
}

}  // namespace

std::string DescriptorFilePath(const std::string& database_path) { return database_path + "-descriptors"; }

UniqueFd::UniqueFd(UniqueFd&& other) noexcept : fd_(std::exchange(other.fd_, -1)) {}

UniqueFd& UniqueFd::operator=(UniqueFd&& other) noexcept {
  if (this != &other) {
    if (fd_ >= 0) close(fd_);
    fd_ = std::exchange(other.fd_, -1);
  }
  return *this;
}

UniqueFd::~UniqueFd() {
  if (fd_ >= 0) close(fd_);
}

DescriptorFile::DescriptorFile(std::string path, UniqueFd fd, std::int64_t file_id, std::int64_t end)
    : path_(std::move(path)), fd_(std::move(fd)), file_id_(file_id), end_(end) {}

Status DescriptorFile::CheckReplaceable(const std::string& path) {
  UniqueFd fd(open(path.c_str(), O_RDONLY | O_CLOEXEC));
  if (fd.get() < 0) {
    if (errno == ENOENT) return Status::Ok();
    return Refused(StatusCode::kPermissionDenied, path, "cannot read it: " + ErrnoText(errno));
  }
  struct stat st {};
  Header header{};
  if (fstat(fd.get(), &st) != 0 || !S_ISREG(st.st_mode)) {
    return Refused(StatusCode::kFailedPrecondition, path, "it is not a regular file");
  }
  if (st.st_size != kDescriptorFileHeaderBytes || !ReadHeader(fd.get(), header) || FileIdOf(header) == 0) {
    return Refused(StatusCode::kFailedPrecondition, path,
                   "it exists (" + std::to_string(st.st_size) +
                       " bytes) but the database names no descriptor file: it is not this database's");
  }
  return Status::Ok();
}

// Written under a temporary name and renamed: the file is either absent or whole.
Result<DescriptorFile> DescriptorFile::Create(const std::string& path) {
  if (Status s = CheckReplaceable(path); !s.ok()) return s;
  const std::string temporary = path + ".new";
  UniqueFd fd(open(temporary.c_str(), O_RDWR | O_CREAT | O_TRUNC | O_CLOEXEC, 0644));
  if (fd.get() < 0) return WriteError(temporary, "create", errno);
  if (Status s = LockExclusively(fd.get(), path); !s.ok()) return s;
  const std::int64_t file_id = NewFileId();
  const Header header = MakeHeader(file_id);
  if (const int err = WriteAll(fd.get(), header.data(), header.size(), 0); err != 0) {
    unlink(temporary.c_str());
    return WriteError(temporary, "write of the header", err);
  }
  if (fsync(fd.get()) != 0) {
    const int err = errno;
    unlink(temporary.c_str());
    return WriteError(temporary, "fsync", err);
  }
  if (rename(temporary.c_str(), path.c_str()) != 0) {
    const int err = errno;
    unlink(temporary.c_str());
    return WriteError(path, "rename into place", err);
  }
  if (Status s = SyncFolderOf(path); !s.ok()) return s;
  return DescriptorFile(path, std::move(fd), file_id, kDescriptorFileHeaderBytes);
}

Result<DescriptorFile> DescriptorFile::Open(const std::string& path, const DescriptorFileState& committed) {
  UniqueFd fd(open(path.c_str(), O_RDWR | O_CLOEXEC));
  if (fd.get() < 0) {
    if (errno == ENOENT) {
      return Refused(StatusCode::kDataLoss, path,
                     "the database names it (" + std::to_string(committed.end) + " bytes committed) but it is missing");
    }
    return Refused(StatusCode::kPermissionDenied, path, "cannot open it: " + ErrnoText(errno));
  }
  if (Status s = LockExclusively(fd.get(), path); !s.ok()) return s;
  struct stat st {};
  Header header{};
  if (fstat(fd.get(), &st) != 0 || !S_ISREG(st.st_mode)) {
    return Refused(StatusCode::kFailedPrecondition, path, "it is not a regular file");
  }
  const std::int64_t file_id = ReadHeader(fd.get(), header) ? FileIdOf(header) : 0;
  if (file_id == 0) return Refused(StatusCode::kFailedPrecondition, path, "it is not a placerec descriptor file");
  if (file_id != committed.file_id) {
    return Refused(StatusCode::kFailedPrecondition, path,
                   "it belongs to another database (file id " + std::to_string(file_id) + ", the database names " +
                       std::to_string(committed.file_id) + ")");
  }
  if (st.st_size < committed.end) {
    return Refused(StatusCode::kDataLoss, path,
                   "it holds " + std::to_string(st.st_size) + " bytes, fewer than the " +
                       std::to_string(committed.end) + " the database committed");
  }
  if (st.st_size > committed.end) {
    // An append whose transaction never committed (a crash, or a failure before COMMIT).
    if (ftruncate(fd.get(), committed.end) != 0) return WriteError(path, "truncate to the committed end", errno);
    spdlog::info("storage: {}: cut {} bytes past the committed end (a write that never committed)", path,
                 st.st_size - committed.end);
  }
  return DescriptorFile(path, std::move(fd), file_id, committed.end);
}

Result<std::int64_t> DescriptorFile::Append(std::span<const std::uint8_t> rows) {
  if (rows.size() % kDescriptorBytes != 0) {
    return InternalError("descriptor rows of " + std::to_string(rows.size()) + " bytes, not a multiple of 128");
  }
  if (const int err = WriteAll(fd_.get(), rows.data(), rows.size(), end_); err != 0) {
    return WriteError(path_, "append", err);
  }
  const std::int64_t at = end_;
  end_ += static_cast<std::int64_t>(rows.size());
  unsynced_ = unsynced_ || !rows.empty();
  return at;
}

Status DescriptorFile::WriteAt(std::int64_t offset, std::span<const std::uint8_t> rows) {
  if (rows.size() % kDescriptorBytes != 0 || offset < kDescriptorFileHeaderBytes || offset % kDescriptorBytes != 0 ||
      offset + static_cast<std::int64_t>(rows.size()) > end_) {
    return InternalError("descriptor rows of " + std::to_string(rows.size()) + " bytes at " + std::to_string(offset) +
                         ": not whole rows inside the file");
  }
  if (const int err = WriteAll(fd_.get(), rows.data(), rows.size(), offset); err != 0) {
    return WriteError(path_, "write", err);
  }
  unsynced_ = unsynced_ || !rows.empty();
  return Status::Ok();
}

Status DescriptorFile::Sync() {
  if (!unsynced_) return Status::Ok();
  if (fdatasync(fd_.get()) != 0) return WriteError(path_, "fdatasync", errno);
  unsynced_ = false;
  return Status::Ok();
}

void DescriptorFile::Rewind(std::int64_t end) {
  end_ = end;
  // Also cuts what a failed append left past the end. Only space is at stake if it fails.
  if (ftruncate(fd_.get(), end) != 0) {
    spdlog::warn("storage: {}: could not cut back to {} bytes: {}", path_, end, ErrnoText(errno));
  }
}

Result<ExternalDescriptorMemory> MapDescriptorFile(const std::string& path, std::int64_t end) {
  if (end <= kDescriptorFileHeaderBytes) return ExternalDescriptorMemory{};
  UniqueFd fd(open(path.c_str(), O_RDONLY | O_CLOEXEC));
  if (fd.get() < 0) return Status(StatusCode::kDataLoss, "descriptor file " + path + ": " + ErrnoText(errno));
  struct stat st {};
  if (fstat(fd.get(), &st) != 0 || st.st_size < end) {
    return Status(StatusCode::kDataLoss, "descriptor file " + path + " holds fewer than the " + std::to_string(end) +
                                             " bytes the database committed");
  }
  const auto bytes = static_cast<std::size_t>(end);
  void* data = mmap(nullptr, bytes, PROT_READ, MAP_SHARED, fd.get(), 0);
  if (data == MAP_FAILED) {
    return ResourceExhaustedError("descriptor file " + path + ": cannot map " + std::to_string(bytes) +
                                  " bytes: " + ErrnoText(errno));
  }
  std::shared_ptr<const void> owner(data, [bytes](const void* p) { munmap(const_cast<void*>(p), bytes); });
  return ExternalDescriptorMemory{std::move(owner), static_cast<const unsigned char*>(data), bytes};
}

}  // namespace placerec::storage
