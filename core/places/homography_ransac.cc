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

// The adjugate of a 3x3 matrix: its inverse up to the factor det, which a
// homography, defined up to scale, does not need.
Matrix3 Adjugate(const Matrix3& m) {
  return {m[4] * m[8] - m[5] * m[7], m[2] * m[7] - m[1] * m[8], m[1] * m[5] - m[2] * m[4],
          m[5] * m[6] - m[3] * m[8], m[0] * m[8] - m[2] * m[6], m[2] * m[3] - m[0] * m[5],
          m[3] * m[7] - m[4] * m[6], m[1] * m[6] - m[0] * m[7], m[0] * m[4] - m[1] * m[3]};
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

// The homography taking the projective basis e1, e2, e3, (1, 1, 1) to the
// sample's four points (Hartley and Zisserman, Multiple View Geometry, 2nd
// ed., section 2.3): the columns p0, p1, p2 scaled by the weights w that
// solve [p0 p1 p2] w = p3, w up to a common factor (the adjugate for the
// inverse). Coordinates relative to the sample's first point, for
// conditioning; `origin` receives that point.
Matrix3 BasisToSample(std::span<const cv::Point2f> p, const Sample& s, cv::Point2d& origin) {
  origin = cv::Point2d(p[s[0]].x, p[s[0]].y);
  std::array<cv::Point2d, kSampleSize> q;
  for (int i = 0; i < kSampleSize; ++i) q[i] = cv::Point2d(p[s[i]].x, p[s[i]].y) - origin;
  const Matrix3 columns{q[0].x, q[1].x, q[2].x, q[0].y, q[1].y, q[2].y, 1, 1, 1};
  const Matrix3 adjugate = Adjugate(columns);
  std::array<double, 3> w{};
  for (int i = 0; i < 3; ++i) w[i] = adjugate[3 * i] * q[3].x + adjugate[3 * i + 1] * q[3].y + adjugate[3 * i + 2];
  Matrix3 basis = columns;
  for (int row = 0; row < 3; ++row) {
    for (int col = 0; col < 3; ++col) basis[3 * row + col] *= w[col];
  }
  return basis;
}

// The homography through the sample's four correspondences, to = H from:
// the basis map of `to` after the inverse of the basis map of `from`, each
// in coordinates relative to its sample's first point, then moved back to
// image coordinates and scaled to h33 = 1. A sample passing DrawSample's
// checks has no three collinear points, so both basis maps are regular.
std::optional<Matrix3> SampleHomography(std::span<const cv::Point2f> from, std::span<const cv::Point2f> to,
                                        const Sample& s) {
  cv::Point2d from_origin, to_origin;
  const Matrix3 to_basis = BasisToSample(to, s, to_origin);
  const Matrix3 from_basis = BasisToSample(from, s, from_origin);
  const Matrix3 shift_from{1, 0, -from_origin.x, 0, 1, -from_origin.y, 0, 0, 1};
  const Matrix3 unshift_to{1, 0, to_origin.x, 0, 1, to_origin.y, 0, 0, 1};
  Matrix3 m = Multiply(unshift_to, Multiply(Multiply(to_basis, Adjugate(from_basis)), shift_from));
  const double largest = std::fabs(*std::max_element(m.begin(), m.end(), [](double a, double b) {
    return std::fabs(a) < std::fabs(b);
  }));
  if (!(largest > 0) || std::fabs(m[8]) < DBL_EPSILON * largest) return std::nullopt;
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
