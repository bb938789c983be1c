// What the storage tests share: temporary folders, file bytes, frames made
// of random descriptors or of the shared photos' pipeline output, and
// field-by-field comparisons of decisions and scenes.
#pragma once

#include <cstdint>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "core/places/place_database.h"
#include "core/scene.h"
#include "storage/store.h"

namespace placerec::testing {

// A fresh folder under the system's temporary directory, removed with everything in it.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }
  std::string File(const std::string& name) const { return (path_ / name).string(); }

 private:
  std::filesystem::path path_;
};

std::vector<std::uint8_t> FileBytes(const std::string& path);
void WriteFileBytes(const std::string& path, const std::vector<std::uint8_t>& bytes);

// A scene of `objects` objects with random descriptors (CV_8U) and keypoints.
StoredScene RandomScene(SceneId id, const std::string& robot, double t, int objects, int descriptors_per_object,
                        std::mt19937& rng);

// A first-frame-like decision: no index objects, no loops.
Decision PlainDecision(StoredScene scene);

// A decision in which every object is an index object founding its own landmark.
Decision FoundingDecision(StoredScene scene);

// A tiny JPEG-looking thumbnail (the store checks the JPEG magic only).
std::vector<std::uint8_t> FakeJpeg(std::size_t bytes, std::uint8_t fill);

SqliteStoreOptions OptionsAt(const std::string& path);
// Opens the store, a test failure (and null) if it cannot.
std::unique_ptr<Store> OpenStore(const SqliteStoreOptions& options);

// Every stored decision, in scene order.
std::vector<Decision> ReadAll(Store& store);

// The pipeline's descriptions of the shared photos of a Strecha set, in order
// (empty when the data is absent): the first `count`, or all when count < 0.
std::vector<SceneDescription> DescribePhotos(const std::string& set, int count);

// Field-by-field equality, descriptors byte for byte; gtest failures name the difference.
void ExpectSameScene(const StoredScene& expected, const StoredScene& actual);
void ExpectSameLoop(const Loop& expected, const Loop& actual);
void ExpectSameDecision(const Decision& expected, const Decision& actual);

}  // namespace placerec::testing
