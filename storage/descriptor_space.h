// Where descriptors go in the descriptor file: the extents deleted scenes
// left (descriptor_free, schema version 4) are reused, best fit, before the
// file grows, so a database held at a bounded size keeps a bounded file.
// Freed extents merge with their free neighbours.
//
//   Result<DescriptorSpace> space = DescriptorSpace::Prepare(connection);
//   Result<std::int64_t> at = space->Place(rows, descriptor_file);  // in the writer's transaction
//   space->Free(offset, bytes);                                      // a deleted object's rows
//
// Why reuse is safe: an extent is free only once the transaction deleting
// its rows has committed, and the scenes are out of the in-memory index
// before that (storage/retention.h), so nothing reads the bytes a later
// transaction writes there. A write into an extent whose transaction then
// fails leaves bytes no committed row names, as an append past the end does.
//
// Thread-compatible: used by the writer thread only, inside its transaction.
#pragma once

#include <cstdint>
#include <memory>
#include <span>

#include "storage/descriptor_file.h"
#include "storage/sqlite_handle.h"

namespace placerec::storage {

class DescriptorSpace {
 public:
  static Result<DescriptorSpace> Prepare(const Connection& connection);
  DescriptorSpace(DescriptorSpace&&) noexcept;
  DescriptorSpace& operator=(DescriptorSpace&&) noexcept;
  ~DescriptorSpace();

  // Writes the rows into the smallest free extent that holds them (its rest
  // stays free), or appends them; returns their offset.
  Result<std::int64_t> Place(std::span<const std::uint8_t> rows, DescriptorFile& file);

  // The extent [offset, offset + bytes) holds no committed row any more.
  Status Free(std::int64_t offset, std::int64_t bytes);

 private:
  struct Statements;
  explicit DescriptorSpace(std::unique_ptr<Statements> statements);
  Status Insert(std::int64_t offset, std::int64_t bytes);
  Status Erase(std::int64_t offset);

  std::unique_ptr<Statements> statements_;
};

}  // namespace placerec::storage
