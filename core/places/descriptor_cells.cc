#include "core/places/descriptor_cells.h"

#include <algorithm>
#include <cmath>

namespace placerec {
namespace {

// Folds the two nearest rows found in one cell into a query row's best so
// far: `cell.nearest` is the cell's row, `frame_row` maps it to the frame.
void Merge(NearestTwo& into, const NearestTwo& cell, const std::vector<int>& frame_row) {
  if (cell.nearest < 0) return;
  const int row = frame_row[static_cast<std::size_t>(cell.nearest)];
  const bool closer =
      cell.nearest_squared < into.nearest_squared || (cell.nearest_squared == into.nearest_squared && row < into.nearest);
  into.second_squared = std::min({std::max(into.nearest_squared, cell.nearest_squared), into.second_squared,
                                  cell.second_squared});
  if (closer) {
    into.nearest_squared = cell.nearest_squared;
    into.nearest = row;
  }
}

}  // namespace

Status DescriptorCellsOptions::Validate() const {
  if (exact_below < 0) return InvalidArgumentError("cells exact_below must be >= 0");
  if (rows_per_cell < 1) return InvalidArgumentError("cells rows_per_cell must be >= 1");
  if (!(probe_share > 0.0 && probe_share <= 1.0)) return InvalidArgumentError("cells probe_share must be in (0, 1]");
  if (refinements < 0) return InvalidArgumentError("cells refinements must be >= 0");
  return Status::Ok();
}

DescriptorCells::DescriptorCells(const DescriptorRows& rows, const DescriptorCellsOptions& options) : rows_(rows) {
  const int n = rows.rows();
  if (n < std::max(options.exact_below, 2)) return;
  const int k = std::max(2, n / options.rows_per_cell);
  for (int c = 0; c < k; ++c) {
    centres_.AppendRow(rows, static_cast<int>(static_cast<long>(c) * n / k));
  }
  std::vector<int> cell_of_row;
  Assign(cell_of_row);
  for (int step = 0; step < options.refinements; ++step) {
    Refine(cell_of_row);
    Assign(cell_of_row);
  }
  cell_rows_.resize(static_cast<std::size_t>(k));
  frame_row_of_.resize(static_cast<std::size_t>(k));
  for (int r = 0; r < n; ++r) {
    const auto c = static_cast<std::size_t>(cell_of_row[static_cast<std::size_t>(r)]);
    cell_rows_[c].AppendRow(rows, r);
    frame_row_of_[c].push_back(r);
  }
  probes_ = std::clamp(static_cast<int>(std::ceil(options.probe_share * k)), 2, k);
}

void DescriptorCells::Assign(std::vector<int>& cell_of_row) const {
  std::vector<NearestTwo> nearest(static_cast<std::size_t>(rows_.rows()));
  placerec::FindNearestTwo(rows_, centres_, nearest, {});
  cell_of_row.resize(nearest.size());
  std::transform(nearest.begin(), nearest.end(), cell_of_row.begin(), [](const NearestTwo& n) { return n.nearest; });
}

// Each centre moves to the rounded mean of its rows; an empty cell keeps
// its centre.
void DescriptorCells::Refine(const std::vector<int>& cell_of_row) {
  const int k = centres_.rows();
  std::vector<long> sums(static_cast<std::size_t>(k) * kDescriptorLength, 0);
  std::vector<int> counts(static_cast<std::size_t>(k), 0);
  for (int r = 0; r < rows_.rows(); ++r) {
    const auto c = static_cast<std::size_t>(cell_of_row[static_cast<std::size_t>(r)]);
    for (int d = 0; d < kDescriptorLength; ++d) {
      sums[c * kDescriptorLength + static_cast<std::size_t>(d)] += rows_.value(r, d);
    }
    ++counts[c];
  }
  cv::Mat means(k, kDescriptorLength, CV_8U);
  for (int c = 0; c < k; ++c) {
    const auto cell = static_cast<std::size_t>(c);
    std::uint8_t* mean = means.ptr<std::uint8_t>(c);
    for (int d = 0; d < kDescriptorLength; ++d) {
      const long sum = sums[cell * kDescriptorLength + static_cast<std::size_t>(d)];
      mean[d] = static_cast<std::uint8_t>(counts[cell] == 0 ? centres_.value(c, d) : (sum + counts[cell] / 2) / counts[cell]);
    }
  }
  centres_ = DescriptorRows{};
  centres_.Append(means);
}

void DescriptorCells::FindNearestTwo(const DescriptorRows& query, std::span<NearestTwo> out) const {
  if (cell_rows_.empty()) {
    placerec::FindNearestTwo(query, rows_, out, {});
    return;
  }
  std::fill(out.begin(), out.end(), NearestTwo{});
  const std::size_t k = cell_rows_.size();
  std::vector<std::int32_t> centre_distances(static_cast<std::size_t>(query.rows()) * k);
  SquaredDistanceMatrix(query, centres_, centre_distances);
  // The query rows that probe each cell, gathered so that each cell is
  // searched once for all of them.
  std::vector<std::vector<int>> query_row_of(k);
  std::vector<int> probed(static_cast<std::size_t>(probes_));
  for (int r = 0; r < query.rows(); ++r) {
    SmallestIndices(std::span<const std::int32_t>(centre_distances.data() + static_cast<std::size_t>(r) * k, k), probed);
    for (const int c : probed) query_row_of[static_cast<std::size_t>(c)].push_back(r);
  }
  std::vector<NearestTwo> in_cell;
  for (std::size_t c = 0; c < k; ++c) {
    if (query_row_of[c].empty()) continue;
    in_cell.resize(query_row_of[c].size());
    FindNearestTwoOfRows(query, query_row_of[c], cell_rows_[c], in_cell);
    for (std::size_t i = 0; i < in_cell.size(); ++i) {
      Merge(out[static_cast<std::size_t>(query_row_of[c][i])], in_cell[i], frame_row_of_[c]);
    }
  }
}

}  // namespace placerec
