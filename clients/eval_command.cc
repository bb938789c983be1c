// placerec eval --sequence FILE: runs a sequence of the shared data through
// the pipeline and the place database, frame by frame in capture order, as a
// robot would, and scores the loops it reports against the ground truth
// (../shared/data/README.md). --baseline runs the peers beside it on the
// same frames (clients/eval_detectors.h); --explain adds the recall ledger;
// --pr-curve draws the detectors' precision-recall curves. With --fig6 PREFIX
// it measures query times against database size instead (the paper's Fig. 6).
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "clients/commands.h"
#include "clients/eval_detectors.h"
#include "clients/eval_fig6.h"
#include "clients/eval_inputs.h"
#include "clients/eval_ledger.h"
#include "clients/eval_report.h"
#include "clients/pr_curve_plot.h"
#include "clients/progress_bar.h"
#include "core/flags/database_flags.h"
#include "core/flags/pipeline_flags.h"
#include "core/segmentation/pipeline.h"

namespace placerec::cli {
namespace {

struct EvalArgs {
  std::string sequence;
  std::string gt;
  std::string ignore;
  std::string detections;
  bool json = false;
  std::vector<std::string> baselines;
  bool explain = false;
  std::string pr_curve;
  DatabaseFlags database;
  std::string fig6;
  std::vector<int> sizes = {10, 20, 40, 60, 80, 100, 120, 140, 160};  // the paper's 60..160 and below
  std::optional<unsigned> shuffle;  // --shuffle: the seed of another order of the frames
  PipelineFlags pipeline;
};

int Fail(const std::string& message) {
  std::cerr << "placerec eval: " << message << "\n";
  return kExitFailure;
}

SiftDatabaseOptions SiftDbOptions(const EvalArgs& args) {
  SiftDatabaseOptions options;
  options.min_time_gap_s = args.database.options.min_time_gap_s;  // the same loop rule for every detector
  options.max_results = 10;
  return options;
}

SiftRansacOptions PeerOptions(const EvalArgs& args) {
  SiftRansacOptions options;
  options.min_time_gap_s = args.database.options.min_time_gap_s;
  return options;
}

// Ours first, then the baselines in the order asked.
std::vector<std::unique_ptr<Detector>> MakeDetectors(const EvalArgs& args) {
  std::vector<std::unique_ptr<Detector>> detectors;
  detectors.push_back(MakeOursDetector(args.database.options));
  for (const std::string& name : args.baselines) {
    if (name == kBaselineSiftDb) detectors.push_back(MakeSiftDbDetector(SiftDbOptions(args)));
    if (name == kBaselineSiftRansac) detectors.push_back(MakeSiftRansacDetector(PeerOptions(args)));
  }
  return detectors;
}

// Every frame described once and handed to each detector in order; with
// --explain, ours traces each loop frame's true partners, and the frames are
// kept to measure the correspondences the ledger reports.
class SequenceRun {
 public:
  SequenceRun(const EvalArgs& args, const EvalInputs& in)
      : args_(args), in_(in), pipeline_(args.pipeline.options), detectors_(MakeDetectors(args)) {
    if (args.explain && in.truth) {
      evaluator_ = std::make_unique<LoopEvaluator>(in.frames, *in.truth, args.database.options.min_time_gap_s);
      partners_ = TruePartners(*evaluator_);
    }
  }

  Status Frame(const SequenceFrame& frame) {
    Result<std::vector<std::uint8_t>> bytes = ReadFrameBytes(frame);
    if (!bytes.ok()) return bytes.status();
    Result<SceneDescription> scene = pipeline_.DescribeEncoded(*bytes);
    if (!scene.ok()) return FrameError(frame, scene.status());
    const auto p = partners_.find(frame.index);
    const std::vector<int>& partners = p != partners_.end() ? p->second : kNoPartners;
    for (std::unique_ptr<Detector>& detector : detectors_) {
      if (Status s = detector->Frame(frame, *scene, partners, evaluator_ ? &traces_ : nullptr); !s.ok()) return s;
    }
    if (evaluator_) {
      scene->superpixel_labels.release();
      for (SalientObject& o : scene->salient_objects) o.contour.clear();
      kept_[frame.index] = std::move(*scene);
    }
    return Status::Ok();
  }

  EvalReport Finish() {
    EvalReport report;
    report.sequence = args_.sequence;
    report.min_gap_s = args_.database.options.min_time_gap_s;
    report.inputs = &in_;
    for (std::unique_ptr<Detector>& detector : detectors_) report.runs.push_back(detector->Finish());
    for (const MethodRun& run : report.runs) report.scores.push_back(Score(in_, run, report.min_gap_s));
    if (evaluator_) report.ledger = Explain(report);
    return report;
  }

 private:
  Ledger Explain(const EvalReport& report) const {
    Ledger ledger = BuildLedger(traces_, SweptDetections(report.runs[0]), *evaluator_, report.scores[0]->full_precision);
    for (const LedgerRow& row : ledger.rows) {
      if (row.partner_index < 0) continue;
      CountCorrespondences(kept_.at(row.query_index), kept_.at(row.partner_index), ledger.share);
    }
    return ledger;
  }

  static inline const std::vector<int> kNoPartners;
  const EvalArgs& args_;
  const EvalInputs& in_;
  Pipeline pipeline_;
  std::vector<std::unique_ptr<Detector>> detectors_;
  std::unique_ptr<LoopEvaluator> evaluator_;   // with --explain and ground truth
  std::map<int, std::vector<int>> partners_;   // loop frame -> its true partners
  std::vector<FrameTrace> traces_;
  std::map<int, SceneDescription> kept_;       // sequence index -> description, with --explain
};

Status WritePrCurve(const EvalReport& report, const std::string& file) {
  std::vector<PrCurve> curves;
  for (std::size_t i = 0; i < report.runs.size(); ++i) {
    if (report.scores[i]) curves.push_back(PrCurve{report.runs[i].name, report.scores[i]->curve});
  }
  // Titled by the sequence's folder (castle-P30, tour, ...), not its whole path.
  const std::string name = std::filesystem::path(report.sequence).parent_path().filename().string();
  return WritePrCurvePng(file, "precision-recall: " + (name.empty() ? report.sequence : name), curves);
}

int RunSequence(const EvalArgs& args, const EvalInputs& in) {
  // Opened before the run so that a bad path fails now, not after it.
  std::ofstream detections_out;
  if (!args.detections.empty()) {
    detections_out.open(args.detections);
    if (!detections_out) return Fail("cannot write " + args.detections);
  }
  if ((!args.pr_curve.empty() || args.explain) && !in.truth) {
    return Fail("--explain and --pr-curve need ground truth (--gt, or gt_pairs.txt beside the sequence)");
  }
  SequenceRun run(args, in);
  ProgressBar bar("eval", static_cast<long>(in.frames.size()));
  for (std::size_t i = 0; i < in.frames.size(); ++i) {
    if (Status s = run.Frame(in.frames[i]); !s.ok()) {
      bar.Finish();
      return Fail(s.message());
    }
    bar.Update(static_cast<long>(i + 1));
  }
  bar.Finish();
  EvalReport report = run.Finish();
  if (!args.detections.empty()) {
    if (Status s = WriteDetections(args.detections, detections_out, report.runs[0].detections); !s.ok()) {
      return Fail(s.message());
    }
  }
  if (!args.pr_curve.empty()) {
    if (Status s = WritePrCurve(report, args.pr_curve); !s.ok()) return Fail(s.message());
    report.pr_curve = args.pr_curve;
  }
  if (args.json) {
    PrintJson(report);
  } else {
    PrintText(report);
  }
  return kExitOk;
}

int RunEval(EvalArgs& args) {
  if (Status s = args.pipeline.Resolve(); !s.ok()) {
    std::cerr << "placerec eval: " << s.message() << "\n";
    return kExitUsage;
  }
  if (Status s = args.database.Resolve(); !s.ok()) {
    std::cerr << "placerec eval: " << s.message() << "\n";
    return kExitUsage;
  }
  Result<EvalInputs> in = LoadEvalInputs(args.sequence, args.gt, args.ignore);
  if (!in.ok()) return Fail(in.status().message());
  if (args.shuffle) {
    in->truth = ShuffleFrames(in->frames, in->truth, *args.shuffle);
  }
  if (args.fig6.empty()) return RunSequence(args, *in);
  const Fig6Request request{args.fig6, args.sizes, args.json, args.sequence};
  return RunFig6(request, *in, args.pipeline.options, args.database.options, SiftDbOptions(args));
}

}  // namespace

void AddEvalCommand(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<EvalArgs>();
  CLI::App* command = app.add_subcommand(
      "eval", "Run a sequence through the place database and score its loops against the ground truth");
  command->add_option("--sequence", args->sequence, "sequence.txt: 'index path robot_id t_seconds' per line")
      ->required();
  command->add_option("--gt", args->gt, "GT pairs 'i j' (default: gt_pairs.txt beside the sequence, if any)");
  command->add_option("--ignore", args->ignore,
                      "pairs whose detection counts neither way (default: ambiguous_pairs.txt beside it, if any)");
  CLI::Option* detections = command->add_option(
      "--detections", args->detections, "write 'query_index matched_index score' per reported loop");
  command->add_flag("--json", args->json, "print one JSON object instead of text");
  command->add_option("--baseline", args->baselines,
                      "also run a baseline on the same frames: sift-ransac (plain SIFT voting + RANSAC "
                      "homography) or sift-db (the full-SIFT database of Fig. 6); may be repeated")
      ->check(CLI::IsMember({kBaselineSiftRansac, kBaselineSiftDb}));
  CLI::Option* explain =
      command->add_flag("--explain", args->explain, "add the recall ledger: where each loop frame's true match was lost");
  CLI::Option* pr_curve = command->add_option("--pr-curve", args->pr_curve,
                                              "draw every detector's precision-recall curve as this PNG");
  CLI::Option* fig6 = command->add_option(
      "--fig6", args->fig6, "measure query time against database size instead: write PREFIX.csv and PREFIX.png");
  command->add_option("--sizes", args->sizes, "database sizes (frames) for --fig6")
      ->delimiter(',')
      ->check(CLI::PositiveNumber)
      ->needs(fig6)
      ->capture_default_str();
  command->add_option("--shuffle", args->shuffle,
                      "decide the frames in another order drawn from this seed, renumbered in that order (photos of "
                      "unrelated places one after another, not a walk)")
      ->excludes(fig6);
  fig6->excludes(detections)->excludes(explain)->excludes(pr_curve);
  args->pipeline.Register(*command);
  args->database.Register(*command);
  command->callback([args, &exit_code] { exit_code = RunEval(*args); });
}

}  // namespace placerec::cli
