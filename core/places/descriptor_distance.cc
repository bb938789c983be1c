#include "core/places/descriptor_distance.h"

#include <algorithm>
#include <optional>
#include <utility>

#include "core/places/descriptor_kernels.h"

namespace placerec {
namespace {

using distance_kernels::kTile;
using distance_kernels::NearestTwoFn;
using distance_kernels::SquaredDistance;
using distance_kernels::SquaredDistancesFn;
using distance_kernels::SmallestIndicesPortable;
using distance_kernels::SquaredDistancesPortable;
#if PLACEREC_X86
using distance_kernels::NearestTwoAvx2;
using distance_kernels::NearestTwoAvx512;
using distance_kernels::SmallestIndicesAvx512;
using distance_kernels::SquaredDistancesAvx2;
using distance_kernels::SquaredDistancesAvx512;
#endif

// Row i in the form a kernel reads: 16-bit values, or bytes (VNNI).
template <typename Value>
const Value* RowOf(const DescriptorRows& rows, int i);
template <>
const std::int16_t* RowOf(const DescriptorRows& rows, int i) {
  return rows.row(i);
}
template <>
const std::uint8_t* RowOf(const DescriptorRows& rows, int i) {
  return rows.byte_row(i);
}

// Copies of query and train in the form `kernel` reads, when either is in
// the other form (only tests and benchmarks that run every kernel ask).
std::optional<std::pair<DescriptorRows, DescriptorRows>> ConvertedFor(DistanceKernel kernel,
                                                                      const DescriptorRows& query,
                                                                      const DescriptorRows& train) {
  const DescriptorRows::Form form = DescriptorRows::FormFor(kernel);
  if (query.form() == form && train.form() == form) return std::nullopt;
  return std::pair{query.InForm(form), train.InForm(form)};
}

// Strictly closer replaces, as OpenCV's batchDistance keeps its k nearest:
// among equal distances the lower train row stays first.
void Offer(NearestTwo& n, int train_row, std::int32_t squared) {
  if (squared < n.nearest_squared) {
    n.second_squared = n.nearest_squared;
    n.nearest_squared = squared;
    n.nearest = train_row;
  } else if (squared < n.second_squared) {
    n.second_squared = squared;
  }
}

}  // namespace

bool KernelSupported(DistanceKernel kernel) {
  switch (kernel) {
    case DistanceKernel::kPortable:
      return true;
    case DistanceKernel::kAvx2:
#if PLACEREC_X86
      return __builtin_cpu_supports("avx2");
#else
      return false;
#endif
    case DistanceKernel::kAvx512Vnni:
#if PLACEREC_X86
      // GCC's checks of AVX-512 features include the OS saving the zmm state.
      return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("avx512f") &&
             __builtin_cpu_supports("avx512bw") && __builtin_cpu_supports("avx512vnni");
#else
      return false;
#endif
  }
  return false;
}

std::span<const DistanceKernel> AllDistanceKernels() {
  static constexpr DistanceKernel kAll[] = {DistanceKernel::kPortable, DistanceKernel::kAvx2,
                                            DistanceKernel::kAvx512Vnni};
  return kAll;
}

DistanceKernel BestDistanceKernel() {
  // Thread-safe static initialisation: the CPU is asked once.
  static const DistanceKernel best = [] {
    const std::span<const DistanceKernel> all = AllDistanceKernels();
    return *std::find_if(all.rbegin(), all.rend(), KernelSupported);
  }();
  return best;
}

const char* KernelName(DistanceKernel kernel) {
  switch (kernel) {
    case DistanceKernel::kPortable:
      return "portable";
    case DistanceKernel::kAvx2:
      return "avx2";
    case DistanceKernel::kAvx512Vnni:
      return "avx512-vnni";
  }
  return "?";
}

namespace {

template <typename Value, typename Visit>
void ForEachTileOf(const DescriptorRows& query, const DescriptorRows& train, SquaredDistancesFn<Value> squared_distances,
                   const std::int32_t* query_norms, Visit visit) {
  const int train_padded = train.padded_rows();
  std::vector<std::int32_t> tile(static_cast<std::size_t>(kTile) * static_cast<std::size_t>(train_padded));
  for (int q0 = 0; q0 < query.rows(); q0 += kTile) {
    squared_distances(RowOf<Value>(query, q0), query_norms + q0, RowOf<Value>(train, 0), train.squared_norms(),
                      train_padded, tile.data());
    visit(q0, std::min(kTile, query.rows() - q0), tile.data());
  }
}

// Calls visit(first query row, rows in the tile, distances) for each tile of
// kTile query rows; distances hold train.padded_rows() values per row.
template <typename Visit>
void ForEachDistanceTile(const DescriptorRows& query, const DescriptorRows& train, DistanceKernel kernel,
                         Visit visit) {
#if PLACEREC_X86
  if (kernel == DistanceKernel::kAvx512Vnni) {
    ForEachTileOf<std::uint8_t>(query, train, SquaredDistancesAvx512, query.shifted_norms(), visit);
    return;
  }
  if (kernel == DistanceKernel::kAvx2) {
    ForEachTileOf<std::int16_t>(query, train, SquaredDistancesAvx2, query.squared_norms(), visit);
    return;
  }
#endif
  ForEachTileOf<std::int16_t>(query, train, SquaredDistancesPortable, query.squared_norms(), visit);
}

// Any kernel: a row of squared distances per query row, scanned.
void ScanDistanceRows(const DescriptorRows& query, const DescriptorRows& train, DistanceKernel kernel,
                      std::span<NearestTwo> out, std::span<int> nearest_query_of_train) {
  const bool want_back = !nearest_query_of_train.empty();
  std::vector<std::int32_t> back_squared(want_back ? static_cast<std::size_t>(train.rows()) : 0, NearestTwo::kNone);
  const int train_padded = train.padded_rows();
  ForEachDistanceTile(query, train, kernel, [&](int q0, int tile_rows, const std::int32_t* tile) {
    for (int r = 0; r < tile_rows; ++r) {
      const std::int32_t* squared = tile + static_cast<std::ptrdiff_t>(r) * train_padded;
      NearestTwo n;  // a local, so that the compiler keeps it in registers
      for (int j = 0; j < train.rows(); ++j) Offer(n, j, squared[j]);
      out[static_cast<std::size_t>(q0 + r)] = n;
      if (!want_back) continue;
      for (int j = 0; j < train.rows(); ++j) {
        if (squared[j] < back_squared[static_cast<std::size_t>(j)]) {
          back_squared[static_cast<std::size_t>(j)] = squared[j];
          nearest_query_of_train[static_cast<std::size_t>(j)] = q0 + r;
        }
      }
    }
  });
}

#if PLACEREC_X86
template <typename Value>
using NearestTwoFn = void (*)(const Value* const* query, const std::int32_t* query_norms, const Value* train,
                              const std::int32_t* train_norms, int pairs, NearestTwo* out);

template <typename Value>
void NearestTwoOfTiles(const DescriptorRows& query, std::span<const int> listed, const DescriptorRows& train,
                       NearestTwoFn<Value> nearest_two, const std::int32_t* kernel_norms, std::span<NearestTwo> out) {
  const int count = listed.empty() ? query.rows() : static_cast<int>(listed.size());
  const int pairs = train.rows() / 2;
  const int last = train.rows() - 1;  // the odd row out, if any
  for (int i0 = 0; i0 < count; i0 += kTile) {
    const Value* rows[kTile];
    int row_of[kTile];
    std::int32_t norms[kTile];
    for (int r = 0; r < kTile; ++r) {
      const int i = std::min(i0 + r, count - 1);  // a short last tile repeats its last row
      row_of[r] = listed.empty() ? i : listed[static_cast<std::size_t>(i)];
      rows[r] = RowOf<Value>(query, row_of[r]);
      norms[r] = kernel_norms[row_of[r]];
    }
    NearestTwo tile[kTile];
    nearest_two(rows, norms, RowOf<Value>(train, 0), train.squared_norms(), pairs, tile);
    if (train.rows() % 2 == 1) {
      for (int r = 0; r < kTile; ++r) {
        Offer(tile[r], last,
              SquaredDistance(rows[r], query.squared_norms()[row_of[r]], RowOf<Value>(train, last),
                              train.squared_norms()[last]));
      }
    }
    const int tile_rows = std::min(kTile, count - i0);
    std::copy(tile, tile + tile_rows, out.begin() + i0);
  }
}

// A vector kernel without the back direction: the neighbours kept in
// registers. The query rows are the listed ones (out[i] for listed[i]), or
// every row in order when `listed` is empty; a tile's rows are read where
// they lie, so listed rows are not copied together first.
void NearestTwoInRegisters(const DescriptorRows& query, std::span<const int> listed, const DescriptorRows& train,
                           DistanceKernel kernel, std::span<NearestTwo> out) {
  if (kernel == DistanceKernel::kAvx512Vnni) {
    NearestTwoOfTiles<std::uint8_t>(query, listed, train, NearestTwoAvx512, query.shifted_norms(), out);
  } else {
    NearestTwoOfTiles<std::int16_t>(query, listed, train, NearestTwoAvx2, query.squared_norms(), out);
  }
}
#endif

}  // namespace

void FindNearestTwo(const DescriptorRows& query, const DescriptorRows& train, std::span<NearestTwo> out,
                    std::span<int> nearest_query_of_train, DistanceKernel kernel) {
  CV_Assert(KernelSupported(kernel));
  CV_Assert(static_cast<int>(out.size()) == query.rows());
  CV_Assert(nearest_query_of_train.empty() || static_cast<int>(nearest_query_of_train.size()) == train.rows());
  std::fill(out.begin(), out.end(), NearestTwo{});
  std::fill(nearest_query_of_train.begin(), nearest_query_of_train.end(), -1);
  if (query.rows() == 0 || train.rows() == 0) return;
  if (const auto converted = ConvertedFor(kernel, query, train)) {
    FindNearestTwo(converted->first, converted->second, out, nearest_query_of_train, kernel);
    return;
  }
#if PLACEREC_X86
  if (kernel != DistanceKernel::kPortable && nearest_query_of_train.empty()) {
    NearestTwoInRegisters(query, {}, train, kernel, out);
    return;
  }
#endif
  ScanDistanceRows(query, train, kernel, out, nearest_query_of_train);
}

void FindNearestTwoOfRows(const DescriptorRows& query, std::span<const int> listed, const DescriptorRows& train,
                          std::span<NearestTwo> out, DistanceKernel kernel) {
  CV_Assert(KernelSupported(kernel));
  CV_Assert(out.size() == listed.size());
  std::fill(out.begin(), out.end(), NearestTwo{});
  if (listed.empty() || train.rows() == 0) return;
  if (const auto converted = ConvertedFor(kernel, query, train)) {
    FindNearestTwoOfRows(converted->first, listed, converted->second, out, kernel);
    return;
  }
#if PLACEREC_X86
  if (kernel != DistanceKernel::kPortable) {
    NearestTwoInRegisters(query, listed, train, kernel, out);
    return;
  }
#endif
  DescriptorRows gathered(query.form());
  gathered.Reserve(static_cast<int>(listed.size()));
  for (const int row : listed) gathered.AppendRow(query, row);
  FindNearestTwo(gathered, train, out, {}, kernel);
}

void SmallestIndices(std::span<const std::int32_t> values, std::span<int> out, DistanceKernel kernel) {
  CV_Assert(KernelSupported(kernel));
  CV_Assert(out.size() <= values.size());
  if (out.empty()) return;
#if PLACEREC_X86
  if (kernel == DistanceKernel::kAvx512Vnni) {
    thread_local std::vector<std::int32_t> left;  // reused: a decision asks thousands of times
    SmallestIndicesAvx512(values, out, left);
    return;
  }
#endif
  SmallestIndicesPortable(values, out);
}

void SquaredDistanceMatrix(const DescriptorRows& query, const DescriptorRows& train, std::span<std::int32_t> out,
                           DistanceKernel kernel) {
  CV_Assert(KernelSupported(kernel));
  CV_Assert(out.size() == static_cast<std::size_t>(query.rows()) * static_cast<std::size_t>(train.rows()));
  if (query.rows() == 0 || train.rows() == 0) return;
  if (const auto converted = ConvertedFor(kernel, query, train)) {
    SquaredDistanceMatrix(converted->first, converted->second, out, kernel);
    return;
  }
  const int train_padded = train.padded_rows();
  ForEachDistanceTile(query, train, kernel, [&](int q0, int tile_rows, const std::int32_t* tile) {
    for (int r = 0; r < tile_rows; ++r) {
      std::copy_n(tile + static_cast<std::ptrdiff_t>(r) * train_padded, train.rows(),
                  out.begin() + static_cast<std::ptrdiff_t>(q0 + r) * train.rows());
    }
  });
}

}  // namespace placerec
