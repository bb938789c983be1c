#include "clients/file_io.h"

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <system_error>

namespace placerec::cli {

Result<std::string> ReadFileBytes(const std::string& path) {
  std::error_code error;
  if (std::filesystem::is_directory(path, error)) return InvalidArgumentError(path + " is a directory");
  const std::uintmax_t size = std::filesystem::file_size(path, error);
  if (error) return NotFoundError("cannot read " + path + ": " + error.message());
  if (size > static_cast<std::uintmax_t>(kMaxInputFileBytes)) {
    return InvalidArgumentError(path + " is over 256 MB");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) return NotFoundError("cannot read " + path + ": " + std::strerror(errno));
  std::string bytes{std::istreambuf_iterator<char>(in), {}};
  if (in.bad()) return NotFoundError("cannot read " + path + ": read error");
  return bytes;
}

Status WriteFileBytes(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) return InternalError("cannot write " + path + ": " + std::strerror(errno));
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  out.close();
  if (!out) return InternalError("cannot write " + path + ": write error");
  return Status::Ok();
}

}  // namespace placerec::cli
