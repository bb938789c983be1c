// What the benchmark binaries share: where the data is, reading files,
// listing photos, medians, and the generator of distinct realistic scenes
// (the photos' salient objects perturbed: descriptor noise, objects
// dropped, keypoints jittered) used by the scale and storage benchmarks.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "core/scene.h"
#include "core/segmentation/pipeline.h"
#include "core/status.h"

namespace placerec::bench {

// $PLACEREC_DATA, else ../shared/data.
std::string DefaultDataDir();

// The whole file as bytes (empty if unreadable).
std::vector<std::uint8_t> ReadBytes(const std::filesystem::path& path);

// The *.jpg files of a folder, sorted; empty if it is not a folder.
std::vector<std::filesystem::path> SortedJpegs(const std::filesystem::path& dir);

// The median; NaN for no values.
double Median(std::vector<double> values);

// The q-quantile (0 <= q <= 1), nearest rank: the smallest value with at
// least q of the values at or below it; NaN for no values.
double Quantile(std::vector<double> values, double q);

// The calling thread's CPU time, ms (CLOCK_THREAD_CPUTIME_ID): other
// processes on a shared machine slow a run down without inflating it much.
double ThreadCpuMs();

// The thread CPU time f takes, ms.
template <typename F>
double ThreadCpuMsOf(F&& f) {
  const double start = ThreadCpuMs();
  f();
  return ThreadCpuMs() - start;
}

// SplitMix64: fast, and plenty for noise.
class Rng {
 public:
  explicit Rng(std::uint64_t seed) : state_(seed) {}
  std::uint64_t Next() {
    std::uint64_t x = (state_ += 0x9e3779b97f4a7c15ULL);
    x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
    x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
    return x ^ (x >> 31);
  }
  double Uniform01() { return static_cast<double>(Next() >> 11) * 0x1.0p-53; }
  float UniformPm(float a) { return static_cast<float>((2.0 * Uniform01() - 1.0) * a); }
  // Uniform in [0, n).
  std::uint32_t Below(std::uint32_t n) {
    return static_cast<std::uint32_t>(((Next() >> 32) * static_cast<std::uint64_t>(n)) >> 32);
  }

 private:
  std::uint64_t state_;
};

// An independent seed for item i of stream `kind`.
std::uint64_t StreamSeed(std::uint64_t base, std::uint64_t kind, std::uint64_t i);

// Adds uniform integer noise in [-a, a] to every value of a CV_32F matrix of
// integers 0..255, clamped, into `out` (CV_32F or CV_8U). Four noise values
// per 64-bit draw (16-bit multiply-shift; the bias is below 1e-4).
void AddNoise(const cv::Mat& in, int a, Rng& rng, cv::Mat& out, int out_type);

// Perturb's object survival probability and keypoint jitter (pixels, each axis).
inline constexpr double kKeepObject = 0.9;
inline constexpr float kJitterPx = 2.0f;

// A distinct version of a photo's description: noise on every descriptor
// value, objects kept with probability kKeepObject, keypoints jittered.
SceneDescription Perturb(const SceneDescription& in, int noise, Rng& rng);

// Descriptors inside the salient objects.
int ObjectDescriptors(const SceneDescription& d);

// The pipeline's description of an image with only what the databases
// read (salient objects without contours; no labels, no regions).
Result<SceneDescription> DescribeSalientObjects(const cv::Mat& image, Pipeline& pipeline);

}  // namespace placerec::bench
