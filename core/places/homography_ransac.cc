#include "core/places/homography_ransac.h"

#include <algorithm>
#include <array>
#include <cfloat>
#include <cmath>
#include <optional>
#include <vector>

namespace placerec {
namespace {

constexpr int kSampleSize = 4;
constexpr int kMaxSampleAttempts = 1000;  // cv::RANSACPointSetRegistrator's maxAttempts
constexpr int kCountBlock = 32;           // points counted between tests of whether a model can still win

using Sample = std::array<int, kSampleSize>;
using Matrix3 = std::array<double, 9>;  // row-major

// SplitMix64 (Steele, Lea and Flood, OOPSLA 2014): small, fast, and every
// seed gives a full-period stream.
class SampleGenerator {
 public:
  explicit SampleGenerator(std::uint64_t seed) : state_(seed) {}

  int Below(int n) { return static_cast<int>(((Next() >> 32) * static_cast<std::uint64_t>(n)) >> 32); }

 private:
  std::uint64_t Next() {
    std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }

  std::uint64_t state_;
};

// cv::haveCollinearPoints over every triple of the sample (OpenCV checks
// each new point against the pairs before it, which covers the same triples).
bool HasCollinearTriple(std::span<const cv::Point2f> p, const Sample& s) {
  for (int i = 2; i < kSampleSize; ++i) {
    for (int j = 0; j < i; ++j) {
      const double dx1 = p[s[j]].x - p[s[i]].x, dy1 = p[s[j]].y - p[s[i]].y;
      for (int k = 0; k < j; ++k) {
        const double dx2 = p[s[k]].x - p[s[i]].x, dy2 = p[s[k]].y - p[s[i]].y;
        if (std::fabs(dx2 * dy1 - dy2 * dx1) <= FLT_EPSILON * (std::fabs(dx1) + std::fabs(dy1) + std::fabs(dx2) + std::fabs(dy2))) {
          return true;
        }
      }
    }
  }
  return false;
}

double Orientation(const cv::Point2f& a, const cv::Point2f& b, const cv::Point2f& c) {
  return (static_cast<double>(b.x) - a.x) * (static_cast<double>(c.y) - a.y) -
         (static_cast<double>(b.y) - a.y) * (static_cast<double>(c.x) - a.x);
}

// OpenCV's HomographyEstimatorCallback::checkSubset: a homography keeps (or,
// for a mirror image, flips) the orientation of every triple of points.
bool OrientationsAgree(std::span<const cv::Point2f> from, std::span<const cv::Point2f> to, const Sample& s) {
  static constexpr int kTriples[4][3] = {{0, 1, 2}, {1, 2, 3}, {0, 2, 3}, {1, 3, 0}};
  int flipped = 0;
  for (const auto& t : kTriples) {
    const double a = Orientation(from[s[t[0]]], from[s[t[1]]], from[s[t[2]]]);
    const double b = Orientation(to[s[t[0]]], to[s[t[1]]], to[s[t[2]]]);
    flipped += a * b < 0;
  }
  return flipped == 0 || flipped == 4;
}

// Four distinct correspondences that pass OpenCV's sample checks, or none
// after kMaxSampleAttempts draws (degenerate point sets).
std::optional<Sample> DrawSample(std::span<const cv::Point2f> from, std::span<const cv::Point2f> to,
                                 SampleGenerator& generator) {
  const int n = static_cast<int>(from.size());
  for (int attempt = 0; attempt < kMaxSampleAttempts; ++attempt) {
    Sample s{};
    for (int i = 0; i < kSampleSize; ++i) {
      s[i] = generator.Below(n);
      if (std::find(s.begin(), s.begin() + i, s[i]) != s.begin() + i) --i;  // drawn already: draw again
    }
    if (!HasCollinearTriple(from, s) && !HasCollinearTriple(to, s) && OrientationsAgree(from, to, s)) return s;
  }
  return std::nullopt;
}

// Hartley's normalisation of the sample's points: centroid to the origin,
// mean distance sqrt(2). x' = scale * (x - centre).
struct Normalisation {
  double cx = 0, cy = 0, scale = 1;
};

std::optional<Normalisation> NormalisationOf(std::span<const cv::Point2f> p, const Sample& s) {
  Normalisation n;
  for (const int i : s) {
    n.cx += p[i].x;
    n.cy += p[i].y;
  }
  n.cx /= kSampleSize;
  n.cy /= kSampleSize;
  double mean_distance = 0;
  for (const int i : s) mean_distance += std::hypot(p[i].x - n.cx, p[i].y - n.cy);
  mean_distance /= kSampleSize;
  if (mean_distance < DBL_EPSILON) return std::nullopt;
  n.scale = std::sqrt(2.0) / mean_distance;
  return n;
}

// Solves the 8x9 augmented system in place (partial pivoting); false when
// it is singular.
bool SolveInPlace(std::array<std::array<double, 9>, 8>& a, std::array<double, 8>& x) {
  constexpr double kSingular = 1e-10;
  for (int col = 0; col < 8; ++col) {
    int pivot = col;
    for (int row = col + 1; row < 8; ++row) {
      if (std::fabs(a[row][col]) > std::fabs(a[pivot][col])) pivot = row;
    }
    if (std::fabs(a[pivot][col]) < kSingular) return false;
    std::swap(a[col], a[pivot]);
    for (int row = col + 1; row < 8; ++row) {
      const double f = a[row][col] / a[col][col];
      for (int k = col; k < 9; ++k) a[row][k] -= f * a[col][k];
    }
  }
  for (int row = 7; row >= 0; --row) {
    double sum = a[row][8];
    for (int k = row + 1; k < 8; ++k) sum -= a[row][k] * x[k];
    x[row] = sum / a[row][row];
  }
  return true;
}

Matrix3 Multiply(const Matrix3& l, const Matrix3& r) {
  Matrix3 p{};
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      for (int k = 0; k < 3; ++k) p[3 * i + j] += l[3 * i + k] * r[3 * k + j];
    }
  }
  return p;
}

// The homography through the sample's four correspondences (h33 = 1 in
// normalised coordinates), scaled to h33 = 1 in image coordinates.
std::optional<Matrix3> SampleHomography(std::span<const cv::Point2f> from, std::span<const cv::Point2f> to,
                                        const Sample& s) {
  const std::optional<Normalisation> nf = NormalisationOf(from, s), nt = NormalisationOf(to, s);
  if (!nf || !nt) return std::nullopt;
  std::array<std::array<double, 9>, 8> a{};
  for (int i = 0; i < kSampleSize; ++i) {
    const double x = nf->scale * (from[s[i]].x - nf->cx), y = nf->scale * (from[s[i]].y - nf->cy);
    const double u = nt->scale * (to[s[i]].x - nt->cx), v = nt->scale * (to[s[i]].y - nt->cy);
    a[2 * i] = {x, y, 1, 0, 0, 0, -x * u, -y * u, u};
    a[2 * i + 1] = {0, 0, 0, x, y, 1, -x * v, -y * v, v};
  }
  std::array<double, 8> h{};
  if (!SolveInPlace(a, h)) return std::nullopt;
  const Matrix3 normalised{h[0], h[1], h[2], h[3], h[4], h[5], h[6], h[7], 1.0};
  const Matrix3 from_normaliser{nf->scale, 0, -nf->scale * nf->cx, 0, nf->scale, -nf->scale * nf->cy, 0, 0, 1};
  const Matrix3 to_denormaliser{1 / nt->scale, 0, nt->cx, 0, 1 / nt->scale, nt->cy, 0, 0, 1};
  Matrix3 m = Multiply(to_denormaliser, Multiply(normalised, from_normaliser));
  if (std::fabs(m[8]) < DBL_EPSILON) return std::nullopt;
  for (double& e : m) e /= m[8];
  return m;
}

// The points as separate coordinate arrays, for the counting loop.
struct PointColumns {
  std::vector<float> fx, fy, tx, ty;
};

PointColumns ColumnsOf(std::span<const cv::Point2f> from, std::span<const cv::Point2f> to) {
  PointColumns c;
  for (std::size_t i = 0; i < from.size(); ++i) {
    c.fx.push_back(from[i].x);
    c.fy.push_back(from[i].y);
    c.tx.push_back(to[i].x);
    c.ty.push_back(to[i].y);
  }
  return c;
}

// Correspondences within the threshold of h (squared transfer error, as
// OpenCV's computeError), or fewer once the rest could not lift the count
// above `best`.
int CountInliers(const Matrix3& h, const PointColumns& p, float threshold_sq, int best) {
  std::array<float, 9> f{};
  std::transform(h.begin(), h.end(), f.begin(), [](double e) { return static_cast<float>(e); });
  const int n = static_cast<int>(p.fx.size());
  int inliers = 0;
  for (int start = 0; start < n; start += kCountBlock) {
    const int end = std::min(n, start + kCountBlock);
    for (int i = start; i < end; ++i) {
      const float w = 1.0f / (f[6] * p.fx[i] + f[7] * p.fy[i] + f[8]);
      const float dx = (f[0] * p.fx[i] + f[1] * p.fy[i] + f[2]) * w - p.tx[i];
      const float dy = (f[3] * p.fx[i] + f[4] * p.fy[i] + f[5]) * w - p.ty[i];
      inliers += dx * dx + dy * dy <= threshold_sq;
    }
    if (inliers + (n - end) <= best) break;
  }
  return inliers;
}

// cv::RANSACUpdateNumIters: the iterations that draw one all-inlier sample
// with the given confidence, never more than `current`.
int UpdatedIterations(double confidence, double outlier_share, int current) {
  const double num = std::log(std::max(1.0 - confidence, DBL_MIN));
  const double all_inliers = std::pow(1.0 - outlier_share, kSampleSize);
  const double denom_base = 1.0 - all_inliers;
  if (denom_base < DBL_MIN) return 0;
  const double denom = std::log(denom_base);
  if (denom >= 0 || -num >= current * (-denom)) return current;
  return static_cast<int>(std::lround(num / denom));
}

}  // namespace

int HomographyInliers(std::span<const cv::Point2f> from, std::span<const cv::Point2f> to,
                      const HomographyRansacOptions& options) {
  const int n = static_cast<int>(from.size());
  if (n < kSampleSize || to.size() != from.size()) return 0;
  const PointColumns columns = ColumnsOf(from, to);
  const float threshold_sq = static_cast<float>(options.threshold_px * options.threshold_px);
  SampleGenerator generator(options.seed);
  int best = 0;
  int iterations = options.max_iterations;
  for (int iteration = 0; iteration < iterations; ++iteration) {
    const std::optional<Sample> sample = DrawSample(from, to, generator);
    if (!sample) break;
    const std::optional<Matrix3> h = SampleHomography(from, to, *sample);
    if (!h) continue;
    const int inliers = CountInliers(*h, columns, threshold_sq, best);
    // OpenCV's rule: a model needs more inliers than its own sample.
    if (inliers > std::max(best, kSampleSize - 1)) {
      best = inliers;
      iterations = UpdatedIterations(options.confidence, static_cast<double>(n - best) / n, iterations);
    }
  }
  return best;
}

}  // namespace placerec
