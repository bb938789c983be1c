// Approximate nearest neighbours among one frame's descriptors: an inverted
// file of k-means cells over the frame, so that a candidate's stored
// descriptor is compared with the rows of its nearest cells only, not with
// every row of the frame.
//
//   DescriptorRows frame_rows;
//   frame_rows.Append(frame.descriptors);
//   DescriptorCells cells(frame_rows, DescriptorCellsOptions{});  // once a frame
//   std::vector<NearestTwo> nearest(stored.rows());
//   cells.FindNearestTwo(stored, nearest);   // nearest[i].nearest: a frame row
//
// Why: step 5 matches every candidate's stored descriptors with all of the
// current frame's (core/places/frame_matcher.h), which exhaustively is the
// frame's rows times the candidate's for each of ~6 candidates a frame, most
// of a decision's time. The peer detector uses FLANN's kd-trees for the same
// reason; on these 128-byte rows FLANN's build and search cost more than our
// exhaustive kernel, while the cells cut the distances computed about
// eightfold with the same kernel (a candidate's matching 3x faster). Probing a share of the cells, not a fixed
// number, keeps the accuracy the same for frames of every size: on
// castle-P30 frames 5 and 6, 99% of the ratio-test matches of the exhaustive
// search are found (core/README.md, "Decision cost").
//
// A query row's second-nearest comes from the probed cells only, so it can
// be farther than the exact one; Lowe's ratio test then passes a few more
// rows, which the geometric check judges like any other.
//
// Thread-compatible: FindNearestTwo is const and uses only its own locals.
#pragma once

#include <span>
#include <vector>

#include "core/places/descriptor_distance.h"
#include "core/status.h"

namespace placerec {

struct DescriptorCellsOptions {
  int exact_below = 512;     // frames with fewer rows than this are searched exhaustively (exact)
  int rows_per_cell = 32;    // the frame's rows per cell on average: cells = rows / this
  double probe_share = 0.1;  // share of the cells a query row searches, nearest centres first (at least 2)
  int refinements = 1;       // k-means (Lloyd) steps after seeding the centres with evenly spaced rows

  Status Validate() const;
};

class DescriptorCells {
 public:
  // `rows` must outlive the cells.
  DescriptorCells(const DescriptorRows& rows, const DescriptorCellsOptions& options);

  // For every query row, its nearest and second-nearest rows of the frame
  // among the probed cells (every row when the frame is searched
  // exhaustively). out.size() must be query.rows().
  void FindNearestTwo(const DescriptorRows& query, std::span<NearestTwo> out) const;

  int cells() const { return static_cast<int>(cell_rows_.size()); }  // 0: exhaustive
  int probes() const { return probes_; }                              // cells searched per query row

 private:
  void Assign(std::vector<int>& cell_of_row) const;
  void Refine(const std::vector<int>& cell_of_row);

  const DescriptorRows& rows_;
  DescriptorRows centres_;
  std::vector<DescriptorRows> cell_rows_;         // each cell's rows, contiguous for the kernel
  std::vector<std::vector<int>> frame_row_of_;    // per cell: the frame row of each of its rows
  int probes_ = 0;
};

}  // namespace placerec
