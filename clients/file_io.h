// Whole-file reads and writes for the networked subcommands: images sent to
// the server, thumbnails received from it.
//
//   Result<std::string> bytes = ReadFileBytes(path);     // NotFound when unreadable
//   Status written = WriteFileBytes(out, thumbnail);
//
// Thread-safe (no shared state).
#pragma once

#include <cstdint>
#include <string>

#include "core/status.h"

namespace placerec::cli {

// Files larger than this are refused before they are read: no image the
// server accepts comes near it.
inline constexpr std::int64_t kMaxInputFileBytes = 256LL << 20;

// The file's bytes. NotFound when it cannot be opened or read,
// InvalidArgument when it is a directory or over kMaxInputFileBytes.
Result<std::string> ReadFileBytes(const std::string& path);

// Writes `bytes` to `path` (replacing it); Internal with the reason on failure.
Status WriteFileBytes(const std::string& path, const std::string& bytes);

}  // namespace placerec::cli
