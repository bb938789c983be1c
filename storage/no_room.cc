#include "storage/no_room.h"

#include <cerrno>
#include <string>

namespace placerec::storage {

bool IsNoRoom(int err) { return err == EFBIG || err == ENOSPC || err == EDQUOT; }

Status NoRoomError(int err, std::string_view context) {
  std::string why = err == EFBIG    ? "the file size limit (RLIMIT_FSIZE) was reached"
                    : err == EDQUOT ? "the disk quota is exhausted"
                                    : "the disk is full";
  return ResourceExhaustedError(why + ": " + std::string(context));
}

}  // namespace placerec::storage
