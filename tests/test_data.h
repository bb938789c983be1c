// Where tests find the shared photos: $PLACEREC_DATA, else the CMake option
// PLACEREC_DATA_DIR (default ../shared/data beside the checkout).
//
//   std::string dir = DataDirOrSkip("strecha-768/castle-P30");  // GTEST_SKIP()s if absent
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace placerec::testing {

// The data root, or nullopt when it does not exist.
std::optional<std::string> DataRoot();

// The whole file as bytes (empty if unreadable).
std::vector<std::uint8_t> ReadFileBytes(const std::string& path);

// All *.jpg under root/relative/images, sorted; empty if absent.
std::vector<std::string> StrechaImages(const std::string& relative);

}  // namespace placerec::testing

// Skips the current test with a clear message when the shared data is absent.
#define PLACEREC_REQUIRE_DATA()                                                          \
  do {                                                                                   \
    if (!::placerec::testing::DataRoot()) {                                              \
      GTEST_SKIP() << "shared data not found: set PLACEREC_DATA to the folder holding "  \
                      "strecha-768/ and corridor/ (default ../shared/data)";             \
    }                                                                                    \
  } while (0)
