// Precision-recall curves of loop detectors on one sequence: frame recall
// (x) against precision (y), both on [0, 1], a series per detector starting
// from (recall 0, precision 1), the legend giving each detector's recall at
// 100% precision.
//
//   std::vector<PrCurve> curves = {{"ours", eval.PrecisionRecallCurve(ours)},
//                                  {"sift-db", eval.PrecisionRecallCurve(sift_db)}};
//   Status written = WritePrCurvePng("castle-P30-pr.png", "castle-P30: loop closing", curves);
//
// Thread-safe (no shared state).
#pragma once

#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "core/evaluation.h"
#include "core/status.h"

namespace placerec::cli {

struct PrCurve {
  std::string name;                 // the detector, as the legend names it
  std::vector<LoopMetrics> points;  // LoopEvaluator::PrecisionRecallCurve: thresholds descending
};

// "ours (R@100%P 0.93)": the name and FullPrecisionOnCurve's recall (0.00
// when no threshold reaches precision 1).
std::string PrCurveLegend(const PrCurve& curve);

// The plot, titled `title` (name the sequence in it).
cv::Mat DrawPrCurves(const std::string& title, const std::vector<PrCurve>& curves);

// DrawPrCurves written as PNG into `file` (replaced); Internal with the
// reason when it cannot be written.
Status WritePrCurvePng(const std::string& file, const std::string& title, const std::vector<PrCurve>& curves);

}  // namespace placerec::cli
