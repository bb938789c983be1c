#include "tests/bench/bench_support.h"

#include <time.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iterator>

namespace placerec::bench {

std::string DefaultDataDir() {
  const char* env = std::getenv("PLACEREC_DATA");
  return env != nullptr && *env != '\0' ? env : "../shared/data";
}

std::vector<std::uint8_t> ReadBytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::vector<std::uint8_t>(std::istreambuf_iterator<char>(in), {});
}

std::vector<std::filesystem::path> SortedJpegs(const std::filesystem::path& dir) {
  std::vector<std::filesystem::path> paths;
  if (!std::filesystem::is_directory(dir)) return paths;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    if (e.path().extension() == ".jpg") paths.push_back(e.path());
  }
  std::sort(paths.begin(), paths.end());
  return paths;
}

double ThreadCpuMs() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) * 1e3 + static_cast<double>(t.tv_nsec) * 1e-6;
}

double Median(std::vector<double> values) {
  if (values.empty()) return std::nan("");
  std::sort(values.begin(), values.end());
  const std::size_t n = values.size();
  return n % 2 == 1 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
}

double Quantile(std::vector<double> values, double q) {
  if (values.empty()) return std::nan("");
  std::sort(values.begin(), values.end());
  const double rank = std::ceil(q * static_cast<double>(values.size()));
  const std::size_t k = static_cast<std::size_t>(std::max(1.0, rank)) - 1;
  return values[std::min(k, values.size() - 1)];
}

std::uint64_t StreamSeed(std::uint64_t base, std::uint64_t kind, std::uint64_t i) {
  Rng r(base ^ (kind * 0x632be59bd9b4e019ULL) ^ (i * 0x9e3779b97f4a7c15ULL));
  r.Next();
  return r.Next();
}

void AddNoise(const cv::Mat& in, int a, Rng& rng, cv::Mat& out, int out_type) {
  out.create(in.rows, in.cols, out_type);
  const std::uint64_t span = static_cast<std::uint64_t>(2 * a + 1);
  for (int r = 0; r < in.rows; ++r) {
    const float* src = in.ptr<float>(r);
    std::uint64_t bits = 0;
    int left = 0;
    for (int c = 0; c < in.cols; ++c) {
      if (left == 0) {
        bits = rng.Next();
        left = 4;
      }
      const int noise = static_cast<int>(((bits & 0xffffu) * span) >> 16) - a;
      bits >>= 16;
      --left;
      const int v = std::clamp(static_cast<int>(src[c]) + noise, 0, 255);
      if (out_type == CV_8U) {
        out.ptr<std::uint8_t>(r)[c] = static_cast<std::uint8_t>(v);
      } else {
        out.ptr<float>(r)[c] = static_cast<float>(v);
      }
    }
  }
}

SceneDescription Perturb(const SceneDescription& in, int noise, Rng& rng) {
  SceneDescription out;
  out.image_size = in.image_size;
  out.sift_total = in.sift_total;
  out.salient_objects.reserve(in.salient_objects.size());
  for (const SalientObject& o : in.salient_objects) {
    if (rng.Uniform01() >= kKeepObject) continue;
    SalientObject& p = out.salient_objects.emplace_back();
    p.region = o.region;
    p.bbox = o.bbox;
    p.area = o.area;
    p.saliency = o.saliency;
    p.keypoints = o.keypoints;
    for (cv::KeyPoint& kp : p.keypoints) {
      kp.pt.x += rng.UniformPm(kJitterPx);
      kp.pt.y += rng.UniformPm(kJitterPx);
    }
    AddNoise(o.descriptors, noise, rng, p.descriptors, CV_32F);
    out.sift_kept += p.descriptors.rows;
  }
  return out;
}

int ObjectDescriptors(const SceneDescription& d) {
  int n = 0;
  for (const SalientObject& o : d.salient_objects) n += o.descriptors.rows;
  return n;
}

Result<SceneDescription> DescribeSalientObjects(const cv::Mat& image, Pipeline& pipeline) {
  Result<SceneDescription> scene = pipeline.Describe(image);
  if (!scene.ok()) return scene.status();
  // Drop what neither database reads.
  scene->superpixel_labels.release();
  scene->region_of.clear();
  scene->regions.clear();
  for (SalientObject& o : scene->salient_objects) o.contour.clear();
  return scene;
}

}  // namespace placerec::bench
