#include "core/opencv_threads.h"

#include <cstdlib>
#include <string>

#include <opencv2/core.hpp>

namespace placerec {

Result<std::optional<int>> ApplyOpenCvThreadsFromEnvironment() {
  const char* value = std::getenv("PLACEREC_OPENCV_THREADS");
  if (value == nullptr || *value == '\0') return std::optional<int>();
  char* end = nullptr;
  const long threads = std::strtol(value, &end, 10);
  if (*end != '\0' || threads < 0 || threads > 1024) {
    return InvalidArgumentError(std::string("PLACEREC_OPENCV_THREADS must be an integer in [0, 1024], not \"") +
                                value + "\"");
  }
  cv::setNumThreads(static_cast<int>(threads));
  return std::optional<int>(static_cast<int>(threads));
}

}  // namespace placerec
