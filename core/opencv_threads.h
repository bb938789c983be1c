// OpenCV's thread count from the environment: PLACEREC_OPENCV_THREADS=N
// calls cv::setNumThreads(N) for the whole process (0: OpenCV's loops run
// on the calling thread). Debian's OpenCV runs its parallel loops on TBB
// and ignores OPENCV_FOR_THREADS_NUM; this is how scripts/sanitize.sh
// thread keeps them off TBB's threads, which ThreadSanitizer cannot see
// into (their joins would read as races). Unset: OpenCV's default.
#pragma once

#include <optional>

#include "core/status.h"

namespace placerec {

// The thread count set from PLACEREC_OPENCV_THREADS, nullopt when it is
// unset or empty; INVALID_ARGUMENT (and nothing set) unless it is an
// integer in [0, 1024].
Result<std::optional<int>> ApplyOpenCvThreadsFromEnvironment();

}  // namespace placerec
