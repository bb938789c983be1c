// The descriptor file beside the database (`<database>-descriptors`): the
// stored objects' SIFT descriptors, 128 bytes a row, appended in commit
// order. object_features keeps each object's offset into it; the table
// descriptor_file keeps the file's id and the end of what is committed.
// Why a file of its own: a rebuild maps it read-only and the index points
// into the mapping, whose pages the page cache already holds, instead of
// copying every descriptor out of SQLite's pages into fresh memory, which
// this VM fills at 0.3-0.7 GB/s (storage/README.md, "Why the rebuild is that fast").
//
// How the two files stay consistent: the writer appends a group's
// descriptors past the committed end, fdatasyncs the file, and only then
// commits the transaction that names them and moves end_offset. So every
// offset in a committed row points at bytes already durable, under
// synchronous FULL or NORMAL alike (a NORMAL commit may reach the disk
// through writeback at any moment, so its descriptors must be there first).
// Bytes past end_offset belong to no commit (a crash or a failed
// transaction left them): the next open cuts them off, the next append
// overwrites them.
//
// Layout: a 128-byte header (magic, format version, row size, the file's
// random id, which the database names too, so that another database's file
// is refused), then the rows. Every offset is a multiple of 128 bytes, so
// rows start 64-byte aligned in a page-aligned mapping.
//
//   Result<DescriptorFile> file = DescriptorFile::Open(path, DescriptorFileState{id, end});
//   Result<std::int64_t> at = file->Append(bytes);   // in the writer's transaction
//   file->Sync();                                     // before COMMIT
//   Result<ExternalDescriptorMemory> mapped = MapDescriptorFile(path, end);  // for a rebuild
//
// Thread-compatible: a DescriptorFile belongs to the writer thread. Mapping
// is safe from any thread, beside the writer: appends only go past every
// committed end.
#pragma once

#include <cstdint>
#include <span>
#include <string>

#include "core/places/descriptor_arena.h"
#include "core/status.h"

namespace placerec::storage {

inline constexpr std::int64_t kDescriptorFileHeaderBytes = 128;

// What the database says of its descriptor file.
struct DescriptorFileState {
  std::int64_t file_id = 0;                         // positive, the same in the file's header
  std::int64_t end = kDescriptorFileHeaderBytes;    // bytes the committed rows use
};

// The descriptor file's path for a database at `database_path`.
std::string DescriptorFilePath(const std::string& database_path);

// An open file descriptor, closed when the owner goes.
class UniqueFd {
 public:
  explicit UniqueFd(int fd) : fd_(fd) {}
  UniqueFd(UniqueFd&& other) noexcept;
  UniqueFd& operator=(UniqueFd&& other) noexcept;
  UniqueFd(const UniqueFd&) = delete;
  UniqueFd& operator=(const UniqueFd&) = delete;
  ~UniqueFd();
  int get() const { return fd_; }

 private:
  int fd_;  // -1 when none
};

class DescriptorFile {
 public:
  // A new file holding its header only, with a new random id, made durable
  // (the file and its folder fsynced) before it is returned. An existing
  // file is replaced only when it holds nothing past a header (a create
  // whose database row never committed); one with rows is refused
  // (FAILED_PRECONDITION) and left untouched.
  static Result<DescriptorFile> Create(const std::string& path);

  // OK when Create may make a file at `path`: none is there, or one holding
  // a header only. Checked before a new database is created beside it.
  static Status CheckReplaceable(const std::string& path);

  // The file the database names. Refused, untouched, when it is missing,
  // not a descriptor file, or another database's (FAILED_PRECONDITION), or
  // shorter than the committed end (DATA_LOSS). Bytes past the end are cut off.
  // Both Create and Open lock the file (flock, exclusive) for as long as
  // the DescriptorFile lives: a second store on the same database, in this
  // process or another, is refused (FAILED_PRECONDITION) rather than let it
  // cut off or overwrite this one's appends.
  static Result<DescriptorFile> Open(const std::string& path, const DescriptorFileState& committed);

  DescriptorFile(DescriptorFile&&) noexcept = default;
  DescriptorFile& operator=(DescriptorFile&&) noexcept = default;

  const std::string& path() const { return path_; }
  std::int64_t file_id() const { return file_id_; }
  // Where the next append goes: the committed end plus this transaction's appends.
  std::int64_t end() const { return end_; }

  // Writes the rows at end() and returns their offset; a multiple of 128
  // bytes. RESOURCE_EXHAUSTED on a full disk or the file size limit,
  // UNAVAILABLE on another I/O error; end() stays where it was.
  Result<std::int64_t> Append(std::span<const std::uint8_t> rows);

  // Writes the rows at `offset`, inside the file (an extent of deleted
  // objects' rows that no committed row uses: descriptor_free). A multiple
  // of 128 bytes; the errors of Append.
  Status WriteAt(std::int64_t offset, std::span<const std::uint8_t> rows);

  // Makes every write durable (fdatasync); nothing to do when none since the last.
  Status Sync();

  // Forgets the appends past `end` (a frame or a transaction that failed)
  // and gives their space back to the file system.
  void Rewind(std::int64_t end);

 private:
  DescriptorFile(std::string path, UniqueFd fd, std::int64_t file_id, std::int64_t end);

  std::string path_;
  UniqueFd fd_;
  std::int64_t file_id_ = 0;
  std::int64_t end_ = kDescriptorFileHeaderBytes;
  bool unsynced_ = false;  // appends since the last Sync
};

// A read-only shared mapping of the file's first `end` bytes, whose owner
// unmaps it. Empty (no data) when end is the header's size. The file must
// be at least `end` long (DATA_LOSS otherwise).
Result<ExternalDescriptorMemory> MapDescriptorFile(const std::string& path, std::int64_t end);

}  // namespace placerec::storage
