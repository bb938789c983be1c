// What the benchmark binaries share: where the data is, reading files,
// listing photos, medians.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace placerec::bench {

// $PLACEREC_DATA, else ../shared/data.
std::string DefaultDataDir();

// The whole file as bytes (empty if unreadable).
std::vector<std::uint8_t> ReadBytes(const std::filesystem::path& path);

// The *.jpg files of a folder, sorted; empty if it is not a folder.
std::vector<std::filesystem::path> SortedJpegs(const std::filesystem::path& dir);

// The median; NaN for no values.
double Median(std::vector<double> values);

}  // namespace placerec::bench
