// What `placerec eval` prints for a sequence run: the detectors' scores
// against the ground truth side by side (text or JSON), and the
// --detections file.
#pragma once

#include <fstream>
#include <optional>
#include <string>
#include <vector>

#include "clients/eval_detectors.h"
#include "clients/eval_inputs.h"
#include "clients/eval_ledger.h"
#include "core/evaluation.h"

namespace placerec::cli {

struct Scored {
  LoopMetrics metrics;
  FullPrecisionPoint full_precision;
  std::vector<LoopMetrics> curve;  // precision and recall at every score threshold
};

struct EvalReport {
  std::string sequence;
  double min_gap_s = 0.0;
  const EvalInputs* inputs = nullptr;
  std::vector<MethodRun> runs;                // ours first
  std::vector<std::optional<Scored>> scores;  // per run; empty without ground truth
  std::optional<Ledger> ledger;               // with --explain
  std::string pr_curve;                       // the PNG written, if any
};

// What the precision-recall sweep counts: the reported loops and those below
// the threshold (MethodRun::below_threshold).
std::vector<Detection> SweptDetections(const MethodRun& run);

// The run's scores, or nullopt without ground truth: the metrics of its
// reported loops; the curve and recall at 100% precision over every swept one.
std::optional<Scored> Score(const EvalInputs& in, const MethodRun& run, double min_gap_s);

double Median(std::vector<double> values);

void PrintText(const EvalReport& report);
void PrintJson(const EvalReport& report);

// 'query_index matched_index score' per detection; `out` was opened on `file`.
Status WriteDetections(const std::string& file, std::ofstream& out, const std::vector<Detection>& detections);

}  // namespace placerec::cli
