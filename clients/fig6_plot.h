// The plot of Fig. 6 of the paper: query time against database size for the
// range-tree database and the full-SIFT database, a matched and an unmatched
// query each, drawn by clients/line_plot.h.
#pragma once

#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "core/status.h"

namespace placerec::cli {

// One database size's measurements.
struct Fig6Row {
  int size = 0;
  int matched_frame = 0;    // sequence index of the matched query
  int unmatched_frame = 0;  // and of the unmatched one
  double ours_matched_ms = 0.0;
  double ours_unmatched_ms = 0.0;
  double sift_matched_ms = 0.0;
  double sift_unmatched_ms = 0.0;
  // The sequence index each query ranked first, -1 for no loop: a check that
  // the matched query finds itself and what the unmatched one (wrongly) found.
  int ours_matched_top = -1;
  int ours_unmatched_top = -1;
  int sift_matched_top = -1;
  int sift_unmatched_top = -1;
};

// The four series as a line plot with axes, ticks and a legend.
cv::Mat DrawFig6(const std::vector<Fig6Row>& rows);

// DrawFig6 written as PNG; Internal with the reason when it cannot be written.
Status WriteFig6Png(const std::string& file, const std::vector<Fig6Row>& rows);

}  // namespace placerec::cli
