// Exact nearest neighbours of SIFT descriptors (128 values 0..255 a row) by
// squared L2 distance in integers: what Lowe's ratio test [2] needs, the
// nearest and second-nearest train row of every query row.
//
//   DescriptorRows query;
//   query.Append(object_a.descriptors);            // CV_8U, 128 columns
//   DescriptorRows train;
//   train.Append(object_b.descriptors);
//   std::vector<NearestTwo> nearest(query.rows());
//   FindNearestTwo(query, train, nearest, {});
//
// The squared distances are exact (||q||^2 + ||t||^2 - 2 q.t in 32-bit
// integers), so the neighbours are the ones OpenCV's BFMatcher finds on the
// same descriptors as floats (its float sums of these integers are exact
// too, and the float square roots of distinct squared distances below 2^22
// differ: SIFT rows have norm about 512, so theirs stay below 2^21), ties
// going to the lower train row as there. The dot products run on byte
// multiply-adds with AVX-512 VNNI (vpdpbusd) or on 16-bit ones with AVX2
// when the CPU has them (checked once at run time), else on a plain loop
// the compiler vectorises for the baseline target; all give the same
// distances.
//
// DescriptorRows is a thread-compatible value; FindNearestTwo is a pure
// function (thread-safe).
#pragma once

#include <cstdint>
#include <limits>
#include <span>
#include <vector>

#include <opencv2/core.hpp>

namespace placerec {

inline constexpr int kDescriptorLength = 128;

// The dot-product kernels; every one gives the same distances.
enum class DistanceKernel {
  kPortable,  // plain C++, vectorised by the compiler for the build's target
  kAvx2,      // 16-bit multiply-adds on 256-bit registers
  kAvx512Vnni,  // byte multiply-accumulates (vpdpbusd) on 512-bit registers
};

// Every kernel, slowest first (the portable one, which every CPU runs).
std::span<const DistanceKernel> AllDistanceKernels();

// The fastest kernel this CPU runs (checked once).
DistanceKernel BestDistanceKernel();
bool KernelSupported(DistanceKernel kernel);
const char* KernelName(DistanceKernel kernel);

// Descriptor rows copied once, with their squared norms, so that one set
// can be matched against many others without converting it again. They are
// held in the form the kernel in use reads: widened to 16 bits for the AVX2
// and portable kernels, bytes for the VNNI kernel (half the memory, and
// appending is a copy). A kernel given rows in the other form works on
// converted copies (tests and benchmarks that run every kernel do).
class DescriptorRows {
 public:
  enum class Form {
    kWidened,  // 16-bit values: the AVX2 and portable kernels
    kBytes,    // bytes and shifted norms: the VNNI kernel
  };
  // The form `kernel` reads.
  static Form FormFor(DistanceKernel kernel) {
    return kernel == DistanceKernel::kAvx512Vnni ? Form::kBytes : Form::kWidened;
  }

  // In the form of this CPU's best kernel.
  DescriptorRows() : DescriptorRows(FormFor(BestDistanceKernel())) {}
  explicit DescriptorRows(Form form) : form_(form) {}

  // Appends the rows of a CV_8U matrix with kDescriptorLength columns.
  void Append(const cv::Mat& descriptors);
  // Appends row `row` of another set (of either form).
  void AppendRow(const DescriptorRows& other, int row);
  // Makes room for this many rows in all, so that appending allocates no more.
  void Reserve(int rows);
  // A copy in the given form.
  DescriptorRows InForm(Form form) const;

  Form form() const { return form_; }
  int rows() const { return rows_; }
  // Row i's values: row() in Form::kWidened, byte_row() in Form::kBytes.
  const std::int16_t* row(int i) const { return values_.data() + static_cast<std::size_t>(i) * kDescriptorLength; }
  const std::uint8_t* byte_row(int i) const { return bytes_.data() + static_cast<std::size_t>(i) * kDescriptorLength; }
  // Value k of row i, in either form.
  int value(int i, int k) const { return form_ == Form::kBytes ? byte_row(i)[k] : row(i)[k]; }
  const std::int32_t* squared_norms() const { return squared_norms_.data(); }
  // Form::kBytes only: each row's squared norm less 256 times the sum of
  // its values, what the VNNI kernel adds to its products with train values
  // shifted by -128 (q.t = q.(t - 128) + 128 sum(q)) to get the exact
  // squared distance.
  const std::int32_t* shifted_norms() const { return shifted_norms_.data(); }
  // Rows held including the zero padding up to a multiple of kRowPadding,
  // which lets the kernels run whole tiles.
  int padded_rows() const { return static_cast<int>(squared_norms_.size()); }

  static constexpr int kRowPadding = 4;

 private:
  // Sizes every array for `rows` rows (zero padding included).
  void Resize(int rows);

  Form form_;
  std::vector<std::int16_t> values_;         // Form::kWidened: padded_rows() x kDescriptorLength
  std::vector<std::uint8_t> bytes_;          // Form::kBytes: padded_rows() x kDescriptorLength
  std::vector<std::int32_t> squared_norms_;  // padded_rows()
  std::vector<std::int32_t> shifted_norms_;  // Form::kBytes: padded_rows()
  int rows_ = 0;
};

// The rows of a CV_8U matrix with kDescriptorLength columns.
DescriptorRows RowsOf(const cv::Mat& descriptors);

// A query row's two nearest train rows as squared distances.
struct NearestTwo {
  static constexpr std::int32_t kNone = std::numeric_limits<std::int32_t>::max();
  int nearest = -1;                   // train row, -1 when train is empty
  std::int32_t nearest_squared = kNone;
  std::int32_t second_squared = kNone;  // kNone when train has one row
};

// For every query row, its nearest and second-nearest train rows (exact;
// ties keep the lower train row). out.size() must be query.rows(). When
// nearest_query_of_train is not empty (size train.rows()), it also receives
// every train row's nearest query row (ties: the lower query row), which the
// mutual check needs, from the same distances. `kernel` must be supported
// (tests and benchmarks pick one; everyone else takes the best).
void FindNearestTwo(const DescriptorRows& query, const DescriptorRows& train, std::span<NearestTwo> out,
                    std::span<int> nearest_query_of_train, DistanceKernel kernel = BestDistanceKernel());

// FindNearestTwo (without the back direction) for the listed query rows
// only, any order, repeats allowed: out[i] for query row listed[i]. The
// vector kernels read the rows where they lie.
void FindNearestTwoOfRows(const DescriptorRows& query, std::span<const int> listed, const DescriptorRows& train,
                          std::span<NearestTwo> out, DistanceKernel kernel = BestDistanceKernel());

// The out.size() smallest of `values`, as their indices into out in
// increasing order of value (equal values: the lower index first); what a
// cell search probes. out.size() must be at most values.size(), and every
// value below NearestTwo::kNone. `kernel` as for FindNearestTwo.
void SmallestIndices(std::span<const std::int32_t> values, std::span<int> out,
                     DistanceKernel kernel = BestDistanceKernel());

// Every squared distance: out[r * train.rows() + j] for query row r and
// train row j; out.size() must be query.rows() * train.rows().
void SquaredDistanceMatrix(const DescriptorRows& query, const DescriptorRows& train, std::span<std::int32_t> out,
                           DistanceKernel kernel = BestDistanceKernel());

}  // namespace placerec
