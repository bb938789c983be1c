#include "tests/test_data.h"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "core/opencv_threads.h"

namespace placerec::testing {
namespace {

// Test processes honour PLACEREC_OPENCV_THREADS as the server does
// (core/opencv_threads.h), before any test runs a pipeline; a bad value
// stops the process, as it stops the server.
const bool kOpenCvThreadsApplied = [] {
  const Result<std::optional<int>> applied = ApplyOpenCvThreadsFromEnvironment();
  if (!applied.ok()) {
    std::fprintf(stderr, "%s\n", applied.status().ToString().c_str());
    std::exit(2);
  }
  return applied->has_value();
}();

}  // namespace

std::optional<std::string> DataRoot() {
  for (const char* var : {"PLACEREC_DATA", "PLACEREC_DATA_DEFAULT"}) {
    const char* value = std::getenv(var);
    if (value != nullptr && *value != '\0') {
      if (std::filesystem::is_directory(value)) return std::string(value);
      return std::nullopt;  // an explicit setting that does not exist means absent
    }
  }
  if (std::filesystem::is_directory("../shared/data")) return std::string("../shared/data");
  return std::nullopt;
}

std::vector<std::uint8_t> ReadFileBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return {};
  return std::vector<std::uint8_t>(std::istreambuf_iterator<char>(in), {});
}

std::vector<std::string> StrechaImages(const std::string& relative) {
  std::vector<std::string> paths;
  const std::optional<std::string> root = DataRoot();
  if (!root) return paths;
  const std::filesystem::path dir = std::filesystem::path(*root) / relative / "images";
  if (!std::filesystem::is_directory(dir)) return paths;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (entry.path().extension() == ".jpg") paths.push_back(entry.path().string());
  }
  std::sort(paths.begin(), paths.end());
  return paths;
}

}  // namespace placerec::testing
