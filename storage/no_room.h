// "No room" errors, said the same way for the database and the descriptor
// file: a full disk (ENOSPC), a quota (EDQUOT), or the process's file size
// limit (EFBIG, RLIMIT_FSIZE) are RESOURCE_EXHAUSTED, and writing works
// again once there is room. Pure functions: thread-safe.
#pragma once

#include <string_view>

#include "core/status.h"

namespace placerec::storage {

// Whether the errno means there is no room to write.
bool IsNoRoom(int err);

// RESOURCE_EXHAUSTED naming which of the three it is (err must be IsNoRoom), then `context`.
Status NoRoomError(int err, std::string_view context);

}  // namespace placerec::storage
