#include "clients/eval_report.h"

#include <algorithm>
#include <cstdio>
#include <iostream>
#include <set>

#include "clients/json_writer.h"

namespace placerec::cli {
namespace {

double Fraction(long part, long whole) { return whole > 0 ? static_cast<double>(part) / whole : 0.0; }

std::size_t RobotCount(const std::vector<SequenceFrame>& frames) {
  std::set<std::string> robots;
  for (const SequenceFrame& f : frames) robots.insert(f.robot.value);
  return robots.size();
}

double MemoryPerScene(const MethodRun& run) {
  return run.scenes_stored > 0 ? static_cast<double>(run.memory_bytes) / static_cast<double>(run.scenes_stored) : 0.0;
}

void WriteMethodJson(JsonWriter& json, const MethodRun& run, const std::optional<Scored>& scored) {
  json.BeginObject();
  json.Key("name").String(run.name);
  json.Key("loops_reported").Integer(static_cast<long long>(run.detections.size()));
  if (run.has_objects) json.Key("below_threshold").Integer(static_cast<long long>(run.below_threshold.size()));
  if (scored) {
    const LoopMetrics& m = scored->metrics;
    json.Key("true").Integer(m.true_detections).Key("false").Integer(m.false_detections);
    json.Key("ignored").Integer(m.ignored_detections).Key("precision").Number(m.precision);
    json.Key("recall").Number(m.recall).Key("loop_frames").Integer(m.loop_frames);
    json.Key("loop_frames_detected").Integer(m.loop_frames_detected);
    json.Key("pair_recall").Number(m.pair_recall).Key("loop_pairs").Integer(m.loop_pairs);
    json.Key("loop_pairs_detected").Integer(m.loop_pairs_detected);
    json.Key("recall_at_full_precision").Number(scored->full_precision.recall);
    if (scored->full_precision.reached) {
      json.Key("full_precision_threshold").Number(scored->full_precision.threshold);
    }
  }
  if (run.has_objects) {
    json.Key("objects_detected").Integer(run.objects_detected);
    json.Key("index_objects").Integer(run.index_objects).Key("landmark_matches").Integer(run.landmark_matches);
    json.Key("candidates").Integer(run.candidates).Key("compared").Integer(run.compared);
  }
  json.Key("sift_detected").Integer(run.sift_detected).Key("sift_stored").Integer(run.sift_stored);
  json.Key("stored_fraction").Number(Fraction(run.sift_stored, run.sift_detected));
  json.Key("memory_bytes").Integer(static_cast<long long>(run.memory_bytes));
  json.Key("scenes_stored").Integer(run.scenes_stored).Key("frames").Integer(run.frames);
  json.Key("memory_per_scene_bytes").Number(MemoryPerScene(run));
  json.Key("median_pipeline_ms").Number(Median(run.describe_ms));
  json.Key("median_decision_ms").Number(Median(run.decide_ms));
  json.EndObject();
}

// One row of the text table: a label and one cell per method.
template <typename Cell>
void Row(const char* label, const std::vector<MethodRun>& runs, Cell cell) {
  std::printf("  %-34s", label);
  for (std::size_t i = 0; i < runs.size(); ++i) std::printf(" %18s", cell(i).c_str());
  std::printf("\n");
}

std::string Format(const char* format, double a, double b = 0.0, double c = 0.0) {
  char text[64];
  std::snprintf(text, sizeof text, format, a, b, c);
  return text;
}

std::string Count(long n) { return std::to_string(n); }

void PrintAccuracy(const std::vector<MethodRun>& runs, const std::vector<std::optional<Scored>>& s) {
  Row("true / false / ignored", runs, [&](std::size_t i) {
    const LoopMetrics& m = s[i]->metrics;
    return Count(m.true_detections) + " / " + Count(m.false_detections) + " / " + Count(m.ignored_detections);
  });
  Row("precision", runs, [&](std::size_t i) { return Format("%.3f", s[i]->metrics.precision); });
  Row("recall (loop frames)", runs, [&](std::size_t i) {
    const LoopMetrics& m = s[i]->metrics;
    return Format("%.3f (%.0f/%.0f)", m.recall, m.loop_frames_detected, m.loop_frames);
  });
  Row("pair recall (loop pairs)", runs, [&](std::size_t i) {
    const LoopMetrics& m = s[i]->metrics;
    return Format("%.3f (%.0f/%.0f)", m.pair_recall, m.loop_pairs_detected, m.loop_pairs);
  });
  Row("recall at 100% precision", runs, [&](std::size_t i) {
    const FullPrecisionPoint& p = s[i]->full_precision;
    return p.reached ? Format("%.3f (>=%.3g)", p.recall, p.threshold) : std::string("0 (none)");
  });
}

void PrintCounts(const std::vector<MethodRun>& runs) {
  Row("objects detected (Table 1)", runs,
      [&](std::size_t i) { return runs[i].has_objects ? Count(runs[i].objects_detected) : std::string("-"); });
  Row("index objects / landmark matches", runs, [&](std::size_t i) {
    return runs[i].has_objects ? Count(runs[i].index_objects) + " / " + Count(runs[i].landmark_matches)
                               : std::string("-");
  });
  Row("candidate scenes / compared", runs, [&](std::size_t i) {
    return runs[i].has_objects ? Count(runs[i].candidates) + " / " + Count(runs[i].compared) : std::string("-");
  });
  Row("SIFT detected (Table 1)", runs, [&](std::size_t i) { return Count(runs[i].sift_detected); });
  Row("SIFT stored (Table 1)", runs, [&](std::size_t i) { return Count(runs[i].sift_stored); });
  Row("descriptors stored", runs, [&](std::size_t i) {
    return Format("%.1f%%", 100.0 * Fraction(runs[i].sift_stored, runs[i].sift_detected));
  });
  Row("scenes stored / frames", runs,
      [&](std::size_t i) { return Count(runs[i].scenes_stored) + " / " + Count(runs[i].frames); });
  Row("database memory (MB)", runs, [&](std::size_t i) { return Format("%.1f", runs[i].memory_bytes / 1e6); });
  Row("memory per stored scene (KB)", runs, [&](std::size_t i) { return Format("%.1f", MemoryPerScene(runs[i]) / 1e3); });
  Row("median frame time, pipeline (ms)", runs, [&](std::size_t i) { return Format("%.1f", Median(runs[i].describe_ms)); });
  Row("median frame time, decision (ms)", runs, [&](std::size_t i) { return Format("%.1f", Median(runs[i].decide_ms)); });
}

}  // namespace

std::vector<Detection> SweptDetections(const MethodRun& run) {
  std::vector<Detection> swept = run.detections;
  swept.insert(swept.end(), run.below_threshold.begin(), run.below_threshold.end());
  return swept;
}

double Median(std::vector<double> values) {
  if (values.empty()) return 0.0;
  const std::size_t mid = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + mid, values.end());
  if (values.size() % 2 == 1) return values[mid];
  const double upper = values[mid];
  return (*std::max_element(values.begin(), values.begin() + mid) + upper) / 2.0;
}

std::optional<Scored> Score(const EvalInputs& in, const MethodRun& run, double min_gap_s) {
  if (!in.truth) return std::nullopt;
  const LoopEvaluator evaluator(in.frames, *in.truth, min_gap_s);
  std::vector<LoopMetrics> curve = evaluator.PrecisionRecallCurve(SweptDetections(run));
  const FullPrecisionPoint full_precision = FullPrecisionOnCurve(curve);
  return Scored{evaluator.Evaluate(run.detections), full_precision, std::move(curve)};
}

void PrintJson(const EvalReport& report) {
  const EvalInputs& in = *report.inputs;
  JsonWriter json;
  json.BeginObject();
  json.Key("sequence").String(report.sequence);
  json.Key("frames").Integer(static_cast<long long>(in.frames.size()));
  json.Key("robots").Integer(static_cast<long long>(RobotCount(in.frames)));
  json.Key("min_gap_s").Number(report.min_gap_s);
  json.Key("gt").String(in.gt_file).Key("ignore").String(in.ignore_file);
  json.Key("methods").BeginArray();
  for (std::size_t i = 0; i < report.runs.size(); ++i) WriteMethodJson(json, report.runs[i], report.scores[i]);
  json.EndArray();
  if (report.ledger) {
    json.Key("ledger");
    WriteLedgerJson(json, *report.ledger);
  }
  if (!report.pr_curve.empty()) json.Key("pr_curve").String(report.pr_curve);
  json.EndObject();
  std::cout << json.str() << "\n";
}

void PrintText(const EvalReport& report) {
  const EvalInputs& in = *report.inputs;
  std::printf("%s: %zu frames, %zu robot(s), min gap %g s\n", report.sequence.c_str(), in.frames.size(),
              RobotCount(in.frames), report.min_gap_s);
  if (in.truth) {
    std::printf("ground truth: %s (%zu pairs, %zu of them loops)\n", in.gt_file.c_str(), in.truth->loops.size(),
                LoopEvaluator(in.frames, *in.truth, report.min_gap_s).loop_pairs().size());
    if (!in.ignore_file.empty()) {
      std::printf("ignored:      %s (%zu pairs)\n", in.ignore_file.c_str(), in.truth->ignored.size());
    }
  } else {
    std::printf("no ground truth (no --gt, no gt_pairs.txt beside the sequence): loops are not scored\n");
  }
  const std::vector<MethodRun>& runs = report.runs;
  std::printf("\n  %-34s", "");
  for (const MethodRun& run : runs) std::printf(" %18s", run.name.c_str());
  std::printf("\n");
  Row("loops reported", runs, [&](std::size_t i) { return Count(static_cast<long>(runs[i].detections.size())); });
  Row("below the threshold (swept only)", runs, [&](std::size_t i) {
    return runs[i].has_objects ? Count(static_cast<long>(runs[i].below_threshold.size())) : std::string("-");
  });
  if (in.truth) PrintAccuracy(runs, report.scores);
  PrintCounts(runs);
  if (runs.size() > 1) {
    std::printf("  (baselines: pipeline = decode + SIFT; sift-db's decision includes the FLANN rebuild after each Add)\n");
  }
  if (report.ledger) PrintLedger(*report.ledger);
  if (!report.pr_curve.empty()) std::printf("\nwrote %s\n", report.pr_curve.c_str());
}

Status WriteDetections(const std::string& file, std::ofstream& out, const std::vector<Detection>& detections) {
  out << "# query_index matched_index score\n";
  for (const Detection& d : detections) {
    char score[32];
    std::snprintf(score, sizeof score, "%.6g", d.score);
    out << d.query_index << ' ' << d.matched_index << ' ' << score << '\n';
  }
  out.close();
  if (!out) return NotFoundError("cannot write " + file);
  return Status::Ok();
}

}  // namespace placerec::cli
