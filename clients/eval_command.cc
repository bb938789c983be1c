// placerec eval --sequence FILE: runs a sequence of the shared data through
// the pipeline and the place database, frame by frame in capture order, as a
// robot would, and scores the loops it reports against the ground truth
// (../shared/data/README.md). With --baseline sift-db the full-SIFT database
// of Fig. 6 runs beside it on the same frames. With --fig6 PREFIX it measures
// query times against database size instead and draws the paper's Fig. 6.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <unordered_map>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "clients/commands.h"
#include "clients/json_writer.h"
#include "core/flags/database_flags.h"
#include "clients/fig6_plot.h"
#include "core/flags/pipeline_flags.h"
#include "clients/progress_bar.h"
#include "core/evaluation.h"
#include "core/segmentation/pipeline.h"
#include "core/places/place_database.h"
#include "core/sequence.h"
#include "core/sift.h"
#include "core/places/sift_database.h"

namespace placerec::cli {
namespace {

constexpr const char* kBaselineSiftDb = "sift-db";
constexpr int kFig6Repeats = 5;      // "median of 5 repeats"
constexpr int kQueryResults = 10;    // loops asked of either database per query

struct EvalArgs {
  std::string sequence;
  std::string gt;
  std::string ignore;
  std::string detections;
  bool json = false;
  std::string baseline;
  DatabaseFlags database;
  std::string fig6;
  std::vector<int> sizes = {10, 20, 40, 60, 80, 100, 120, 140, 160};  // the paper's 60..160 and below
  PipelineFlags pipeline;
};

using Clock = std::chrono::steady_clock;

double MsSince(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

double Median(std::vector<double> values) {
  if (values.empty()) return 0.0;
  const std::size_t mid = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + mid, values.end());
  if (values.size() % 2 == 1) return values[mid];
  const double upper = values[mid];
  return (*std::max_element(values.begin(), values.begin() + mid) + upper) / 2.0;
}

int Fail(const std::string& message) {
  std::cerr << "placerec eval: " << message << "\n";
  return kExitFailure;
}

// ---------------------------------------------------------------------------
// Inputs: the sequence and its ground truth.

struct Inputs {
  std::vector<SequenceFrame> frames;
  std::string gt_file;      // empty when there is no ground truth
  std::string ignore_file;  // empty when nothing is ignored
  std::optional<GroundTruth> truth;  // set when gt_file is
};

// `name` beside the sequence file, or "" when there is none: the defaults of
// --gt and --ignore, so that a sequence folder evaluates with no flags.
std::string Beside(const std::string& sequence, const char* name) {
  const std::filesystem::path path = std::filesystem::path(sequence).parent_path() / name;
  std::error_code ec;
  return std::filesystem::is_regular_file(path, ec) ? path.string() : std::string();
}

Result<PairSet> LoadPairs(const std::string& file, const std::vector<SequenceFrame>& frames) {
  Result<PairSet> pairs = ReadPairs(file);
  if (!pairs.ok()) return pairs.status();
  if (Status s = CheckPairsInSequence(*pairs, frames); !s.ok()) {
    return InvalidArgumentError(file + ": " + s.message());
  }
  return pairs;
}

Result<Inputs> LoadInputs(const EvalArgs& args) {
  Inputs in;
  Result<std::vector<SequenceFrame>> frames = ReadSequence(args.sequence);
  if (!frames.ok()) return frames.status();
  if (frames->empty()) return InvalidArgumentError(args.sequence + ": no frames");
  in.frames = std::move(*frames);
  in.gt_file = args.gt.empty() ? Beside(args.sequence, "gt_pairs.txt") : args.gt;
  in.ignore_file = args.ignore.empty() ? Beside(args.sequence, "ambiguous_pairs.txt") : args.ignore;
  GroundTruth truth;
  if (!in.ignore_file.empty()) {
    Result<PairSet> ignored = LoadPairs(in.ignore_file, in.frames);
    if (!ignored.ok()) return ignored.status();
    truth.ignored = std::move(*ignored);
  }
  if (!in.gt_file.empty()) {
    Result<PairSet> loops = LoadPairs(in.gt_file, in.frames);
    if (!loops.ok()) return loops.status();
    truth.loops = std::move(*loops);
    in.truth = std::move(truth);
  }
  return in;
}

Result<std::vector<std::uint8_t>> ReadBytes(const SequenceFrame& frame) {
  std::ifstream in(frame.path, std::ios::binary);
  std::vector<std::uint8_t> bytes;
  if (in) bytes.assign(std::istreambuf_iterator<char>(in), {});
  if (!in && !in.eof()) {
    return NotFoundError("frame " + std::to_string(frame.index) + ": cannot read " + frame.path);
  }
  return bytes;
}

Status FrameError(const SequenceFrame& frame, const Status& status) {
  return Status(status.code(),
                "frame " + std::to_string(frame.index) + " (" + frame.path + "): " + status.message());
}

PlaceDatabaseOptions DatabaseOptions(const EvalArgs& args) { return args.database.options; }

SiftDatabaseOptions BaselineOptions(const EvalArgs& args) {
  SiftDatabaseOptions options;
  options.min_time_gap_s = args.database.options.min_time_gap_s;  // the same loop rule for both
  options.max_results = kQueryResults;
  return options;
}

// ---------------------------------------------------------------------------
// The sequence run: every frame described, decided and applied in order.

struct MethodRun {
  std::string name;
  bool has_objects = true;  // the baseline stores frames, not objects
  std::vector<Detection> detections;
  long objects_detected = 0;
  long sift_detected = 0;
  long sift_stored = 0;
  std::size_t memory_bytes = 0;
  // Totals of the place database's step 3-5 counts (DecisionStats): where a
  // missed loop was lost.
  long index_objects = 0;
  long landmark_matches = 0;
  long candidates = 0;
  long compared = 0;
  std::vector<double> describe_ms;  // per frame: image to what the database takes
  std::vector<double> decide_ms;    // per frame: the database's decision
};

// The baseline's half of one frame: re-extracts every SIFT descriptor (the
// scene description keeps only those inside salient objects), decides, adds.
class BaselineRunner {
 public:
  BaselineRunner(const EvalArgs& args, const SiftOptions& sift)
      : extractor_(sift), database_(BaselineOptions(args)) {
    run_.name = kBaselineSiftDb;
    run_.has_objects = false;
  }

  Status Frame(const SequenceFrame& frame, const cv::Mat& image, double decode_ms) {
    const Clock::time_point start = Clock::now();
    Result<SiftFeatures> features = extractor_.Extract(image);
    if (!features.ok()) return FrameError(frame, features.status());
    // Decoding is part of either method's way from bytes to descriptors.
    run_.describe_ms.push_back(decode_ms + MsSince(start));
    const Clock::time_point decide_start = Clock::now();
    // Timed as a robot would see it: the lazy FLANN rebuild after the last
    // Add happens inside this call.
    Result<std::vector<Loop>> loops = database_.Decide(features->descriptors, frame.robot, frame.time);
    run_.decide_ms.push_back(MsSince(decide_start));
    if (!loops.ok()) return FrameError(frame, loops.status());
    for (const Loop& loop : *loops) {
      const auto m = frame_of_.find(loop.scene.value);
      if (m == frame_of_.end()) {
        return FrameError(frame, InternalError("loop with unknown scene " + std::to_string(loop.scene.value)));
      }
      run_.detections.push_back({frame.index, m->second, loop.score});
    }
    const SceneId id{static_cast<std::int64_t>(frame_of_.size()) + 1};
    if (Status s = database_.Add(id, frame.robot, frame.time, features->descriptors); !s.ok()) {
      return FrameError(frame, s);
    }
    frame_of_[id.value] = frame.index;
    run_.sift_detected += features->descriptors.rows;
    return Status::Ok();
  }

  MethodRun Finish() {
    run_.sift_stored = static_cast<long>(database_.descriptors());
    run_.memory_bytes = database_.memory_bytes();
    return std::move(run_);
  }

 private:
  SiftExtractor extractor_;
  SiftDatabase database_;
  std::unordered_map<std::int64_t, int> frame_of_;  // scene id -> sequence index
  MethodRun run_;
};

class SequenceRunner {
 public:
  explicit SequenceRunner(const EvalArgs& args)
      : pipeline_(args.pipeline.options), database_(DatabaseOptions(args)) {
    run_.name = "ours";
    if (args.baseline == kBaselineSiftDb) {
      baseline_ = std::make_unique<BaselineRunner>(args, args.pipeline.options.sift);
    }
  }

  Status Frame(const SequenceFrame& frame) {
    Result<std::vector<std::uint8_t>> bytes = ReadBytes(frame);
    if (!bytes.ok()) return bytes.status();
    cv::Mat image;
    const Clock::time_point start = Clock::now();
    Result<SceneDescription> scene = pipeline_.DescribeEncoded(*bytes, baseline_ ? &image : nullptr);
    run_.describe_ms.push_back(MsSince(start));
    if (!scene.ok()) return FrameError(frame, scene.status());
    if (Status s = Decide(frame, *scene); !s.ok()) return s;
    run_.objects_detected += static_cast<long>(scene->salient_objects.size());
    run_.sift_detected += scene->sift_total;
    if (baseline_) return baseline_->Frame(frame, image, scene->timings.decode_ms);
    return Status::Ok();
  }

  // Ours first, then the baseline when it ran.
  std::vector<MethodRun> Finish() {
    const PlaceDatabaseStats stats = database_.stats();
    run_.sift_stored = static_cast<long>(stats.descriptors);
    run_.memory_bytes = stats.memory_bytes;
    std::vector<MethodRun> runs;
    runs.push_back(std::move(run_));
    if (baseline_) runs.push_back(baseline_->Finish());
    return runs;
  }

 private:
  Status Decide(const SequenceFrame& frame, const SceneDescription& scene) {
    const Clock::time_point start = Clock::now();
    Result<Decision> decision = database_.Decide(scene, frame.robot, frame.time);
    run_.decide_ms.push_back(MsSince(start));
    if (!decision.ok()) return FrameError(frame, decision.status());
    database_.Apply(*decision);
    frame_of_[decision->scene.id.value] = frame.index;
    run_.index_objects += decision->stats.index_objects;
    run_.landmark_matches += decision->stats.landmark_matches;
    run_.candidates += decision->stats.candidates;
    run_.compared += decision->stats.compared;
    for (const Loop& loop : decision->loops) {
      const auto m = frame_of_.find(loop.scene.value);
      if (m == frame_of_.end()) {
        return FrameError(frame, InternalError("loop with unknown scene " + std::to_string(loop.scene.value)));
      }
      run_.detections.push_back({frame.index, m->second, loop.score});
    }
    return Status::Ok();
  }

  Pipeline pipeline_;
  PlaceDatabase database_;
  std::unordered_map<std::int64_t, int> frame_of_;  // scene id -> sequence index
  MethodRun run_;
  std::unique_ptr<BaselineRunner> baseline_;
};

// ---------------------------------------------------------------------------
// Reporting.

struct Scored {
  LoopMetrics metrics;
  FullPrecisionPoint full_precision;
};

std::optional<Scored> Score(const Inputs& in, const MethodRun& run, double min_gap) {
  if (!in.truth) return std::nullopt;
  const LoopEvaluator evaluator(in.frames, *in.truth, min_gap);
  return Scored{evaluator.Evaluate(run.detections), evaluator.RecallAtFullPrecision(run.detections)};
}

double Fraction(long part, long whole) { return whole > 0 ? static_cast<double>(part) / whole : 0.0; }

std::size_t RobotCount(const std::vector<SequenceFrame>& frames) {
  std::set<std::string> robots;
  for (const SequenceFrame& f : frames) robots.insert(f.robot.value);
  return robots.size();
}

void WriteMethodJson(JsonWriter& json, const MethodRun& run, const std::optional<Scored>& scored) {
  json.BeginObject();
  json.Key("name").String(run.name);
  json.Key("loops_reported").Integer(static_cast<long long>(run.detections.size()));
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
  json.Key("median_pipeline_ms").Number(Median(run.describe_ms));
  json.Key("median_decision_ms").Number(Median(run.decide_ms));
  json.EndObject();
}

void PrintJson(const EvalArgs& args, const Inputs& in, const std::vector<MethodRun>& runs,
               const std::vector<std::optional<Scored>>& scores) {
  JsonWriter json;
  json.BeginObject();
  json.Key("sequence").String(args.sequence);
  json.Key("frames").Integer(static_cast<long long>(in.frames.size()));
  json.Key("robots").Integer(static_cast<long long>(RobotCount(in.frames)));
  json.Key("min_gap_s").Number(args.database.options.min_time_gap_s);
  json.Key("gt").String(in.gt_file).Key("ignore").String(in.ignore_file);
  json.Key("ours");
  WriteMethodJson(json, runs[0], scores[0]);
  if (runs.size() > 1) {
    json.Key("baseline");
    WriteMethodJson(json, runs[1], scores[1]);
  }
  json.EndObject();
  std::cout << json.str() << "\n";
}

// One row of the text table: a label and one cell per method.
template <typename Cell>
void Row(const char* label, const std::vector<MethodRun>& runs, Cell cell) {
  std::printf("  %-32s", label);
  for (std::size_t i = 0; i < runs.size(); ++i) std::printf(" %16s", cell(i).c_str());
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
    return p.reached ? Format("%.3f (>=%.3f)", p.recall, p.threshold) : std::string("0 (none)");
  });
}

void PrintText(const EvalArgs& args, const Inputs& in, const std::vector<MethodRun>& runs,
               const std::vector<std::optional<Scored>>& scores) {
  std::printf("%s: %zu frames, %zu robot(s), min gap %g s\n", args.sequence.c_str(), in.frames.size(),
              RobotCount(in.frames), args.database.options.min_time_gap_s);
  if (in.truth) {
    std::printf("ground truth: %s (%zu pairs, %zu of them loops)\n", in.gt_file.c_str(),
                in.truth->loops.size(), LoopEvaluator(in.frames, *in.truth, args.database.options.min_time_gap_s).loop_pairs().size());
    if (!in.ignore_file.empty()) {
      std::printf("ignored:      %s (%zu pairs)\n", in.ignore_file.c_str(), in.truth->ignored.size());
    }
  } else {
    std::printf("no ground truth (no --gt, no gt_pairs.txt beside the sequence): loops are not scored\n");
  }
  std::printf("\n  %-32s", "");
  for (const MethodRun& run : runs) std::printf(" %16s", run.name.c_str());
  std::printf("\n");
  Row("loops reported", runs, [&](std::size_t i) { return Count(static_cast<long>(runs[i].detections.size())); });
  if (in.truth) PrintAccuracy(runs, scores);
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
  Row("database memory (MB)", runs, [&](std::size_t i) { return Format("%.1f", runs[i].memory_bytes / 1e6); });
  Row("median frame time, pipeline (ms)", runs, [&](std::size_t i) { return Format("%.1f", Median(runs[i].describe_ms)); });
  Row("median frame time, decision (ms)", runs, [&](std::size_t i) { return Format("%.1f", Median(runs[i].decide_ms)); });
  if (runs.size() > 1) {
    std::printf("  (sift-db: pipeline = decode + SIFT; its decision includes the FLANN rebuild after each Add)\n");
  }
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

int RunSequence(const EvalArgs& args, const Inputs& in) {
  // Opened before the run so that a bad path fails now, not after it.
  std::ofstream detections_out;
  if (!args.detections.empty()) {
    detections_out.open(args.detections);
    if (!detections_out) return Fail("cannot write " + args.detections);
  }
  SequenceRunner runner(args);
  ProgressBar bar("eval", static_cast<long>(in.frames.size()));
  for (std::size_t i = 0; i < in.frames.size(); ++i) {
    if (Status s = runner.Frame(in.frames[i]); !s.ok()) {
      bar.Finish();
      return Fail(s.message());
    }
    bar.Update(static_cast<long>(i + 1));
  }
  bar.Finish();
  const std::vector<MethodRun> runs = runner.Finish();
  std::vector<std::optional<Scored>> scores;
  for (const MethodRun& run : runs) scores.push_back(Score(in, run, args.database.options.min_time_gap_s));
  if (!args.detections.empty()) {
    if (Status s = WriteDetections(args.detections, detections_out, runs[0].detections); !s.ok()) {
      return Fail(s.message());
    }
  }
  if (args.json) {
    PrintJson(args, in, runs, scores);
  } else {
    PrintText(args, in, runs, scores);
  }
  return kExitOk;
}

// ---------------------------------------------------------------------------
// Fig. 6: query time against database size.


// One query frame's medians and top results in both databases.
struct QueryTiming {
  double ours_ms = 0.0;
  double sift_ms = 0.0;
  int ours_top = -1;
  int sift_top = -1;
};

// A frame as both databases take it, described once.
struct Described {
  SceneDescription scene;
  cv::Mat sift;  // every descriptor of the frame
};

class Fig6Runner {
 public:
  Fig6Runner(const EvalArgs& args, const Inputs& in)
      : in_(in),
        pipeline_(args.pipeline.options),
        extractor_(args.pipeline.options.sift),
        ours_(DatabaseOptions(args)),
        sift_(BaselineOptions(args)),
        described_(in.frames.size()) {}

  // Grows both databases to `size` frames and times the two queries.
  Result<Fig6Row> Measure(int size) {
    for (; built_ < size; ++built_) {
      if (Status s = Add(built_); !s.ok()) return s;
    }
    Fig6Row row;
    row.size = size;
    const int matched = (size - 1) / 2;  // a frame in the database, away from either end
    const int unmatched = UnmatchedPosition(size);
    row.matched_frame = in_.frames[matched].index;
    row.unmatched_frame = in_.frames[unmatched].index;
    if (in_.truth && RevisitsDatabase(unmatched, size)) {
      std::cerr << "placerec eval: size " << size << ": every frame outside the database revisits it; "
                << "frame " << row.unmatched_frame << " stands in for the unmatched query\n";
    }
    Result<QueryTiming> m = Time(matched);
    if (!m.ok()) return m.status();
    Result<QueryTiming> u = Time(unmatched);
    if (!u.ok()) return u.status();
    row.ours_matched_ms = m->ours_ms;
    row.sift_matched_ms = m->sift_ms;
    row.ours_matched_top = m->ours_top;
    row.sift_matched_top = m->sift_top;
    row.ours_unmatched_ms = u->ours_ms;
    row.sift_unmatched_ms = u->sift_ms;
    row.ours_unmatched_top = u->ours_top;
    row.sift_unmatched_top = u->sift_top;
    return row;
  }

 private:
  Result<const Described*> Get(int position) {
    std::optional<Described>& slot = described_[position];
    if (slot) return &*slot;
    const SequenceFrame& frame = in_.frames[position];
    Result<std::vector<std::uint8_t>> bytes = ReadBytes(frame);
    if (!bytes.ok()) return bytes.status();
    cv::Mat image;
    Result<SceneDescription> scene = pipeline_.DescribeEncoded(*bytes, &image);
    if (!scene.ok()) return FrameError(frame, scene.status());
    Result<SiftFeatures> features = extractor_.Extract(image);
    if (!features.ok()) return FrameError(frame, features.status());
    // Kept for every frame: drop what neither database reads.
    scene->superpixel_labels.release();
    for (SalientObject& o : scene->salient_objects) o.contour.clear();
    slot = Described{std::move(*scene), features->descriptors};
    return &*slot;
  }

  Status Add(int position) {
    Result<const Described*> d = Get(position);
    if (!d.ok()) return d.status();
    const SequenceFrame& frame = in_.frames[position];
    Result<Decision> decision = ours_.Decide((*d)->scene, frame.robot, frame.time);
    if (!decision.ok()) return FrameError(frame, decision.status());
    ours_.Apply(*decision);
    ours_frame_of_[decision->scene.id.value] = frame.index;
    const SceneId sift_id{position + 1};
    sift_frame_of_[sift_id.value] = frame.index;
    return sift_.Add(sift_id, frame.robot, frame.time, (*d)->sift);
  }

  // "The next frame of a different place": the first frame not in the
  // database that has no GT or ambiguous pair with any frame in it; without
  // ground truth (or when every later frame revisits), the next frame.
  int UnmatchedPosition(int size) const {
    if (in_.truth) {
      for (int p = size; p < static_cast<int>(in_.frames.size()); ++p) {
        if (!RevisitsDatabase(p, size)) return p;
      }
    }
    return size;
  }

  bool RevisitsDatabase(int position, int size) const {
    const int q = in_.frames[position].index;
    for (int p = 0; p < size; ++p) {
      const std::pair<int, int> key = std::minmax(q, in_.frames[p].index);
      if (in_.truth->loops.contains(key) || in_.truth->ignored.contains(key)) return true;
    }
    return false;
  }

  static int TopFrame(const std::vector<Loop>& loops, const std::unordered_map<std::int64_t, int>& frame_of) {
    if (loops.empty()) return -1;
    const auto it = frame_of.find(loops.front().scene.value);
    return it == frame_of.end() ? -1 : it->second;
  }

  // Median of kFig6Repeats timed queries of each database, after one untimed
  // query that builds the SIFT database's FLANN index (the paper times the
  // query, not the build) and warms both up.
  Result<QueryTiming> Time(int position) {
    Result<const Described*> d = Get(position);
    if (!d.ok()) return d.status();
    const Described& frame = **d;
    QueryTiming timing;
    Result<std::vector<Loop>> sift_loops = sift_.Query(frame.sift, kQueryResults);
    if (!sift_loops.ok()) return sift_loops.status();
    timing.sift_top = TopFrame(*sift_loops, sift_frame_of_);
    Result<std::vector<Loop>> ours_loops = ours_.Query(frame.scene, kQueryResults);
    if (!ours_loops.ok()) return ours_loops.status();
    timing.ours_top = TopFrame(*ours_loops, ours_frame_of_);
    std::vector<double> ours_times, sift_times;
    for (int i = 0; i < kFig6Repeats; ++i) {
      Clock::time_point start = Clock::now();
      if (Result<std::vector<Loop>> r = ours_.Query(frame.scene, kQueryResults); !r.ok()) return r.status();
      ours_times.push_back(MsSince(start));
      start = Clock::now();
      if (Result<std::vector<Loop>> r = sift_.Query(frame.sift, kQueryResults); !r.ok()) return r.status();
      sift_times.push_back(MsSince(start));
    }
    timing.ours_ms = Median(ours_times);
    timing.sift_ms = Median(sift_times);
    return timing;
  }

  const Inputs& in_;
  Pipeline pipeline_;
  SiftExtractor extractor_;
  PlaceDatabase ours_;
  SiftDatabase sift_;
  std::vector<std::optional<Described>> described_;  // by sequence position
  int built_ = 0;                                    // frames in both databases
  std::unordered_map<std::int64_t, int> ours_frame_of_;  // scene id -> sequence index
  std::unordered_map<std::int64_t, int> sift_frame_of_;
};

// The requested sizes that leave at least one frame outside the database
// for the unmatched query, ascending, each once.
std::vector<int> UsableSizes(std::vector<int> sizes, std::size_t frames) {
  std::sort(sizes.begin(), sizes.end());
  sizes.erase(std::unique(sizes.begin(), sizes.end()), sizes.end());
  std::vector<int> usable;
  std::string skipped;
  for (int size : sizes) {
    if (static_cast<std::size_t>(size) < frames) {
      usable.push_back(size);
    } else {
      skipped += (skipped.empty() ? "" : ",") + std::to_string(size);
    }
  }
  if (!skipped.empty()) {
    std::cerr << "placerec eval: sizes " << skipped << " skipped: the sequence has " << frames
              << " frames and the unmatched query needs one outside the database\n";
  }
  return usable;
}

Status WriteFig6Csv(const std::string& file, std::ofstream& out, const std::vector<Fig6Row>& rows) {
  out << "size,ours_matched_ms,ours_unmatched_ms,sift_matched_ms,sift_unmatched_ms\n";
  for (const Fig6Row& r : rows) {
    char line[160];
    std::snprintf(line, sizeof line, "%d,%.4f,%.4f,%.4f,%.4f\n", r.size, r.ours_matched_ms,
                  r.ours_unmatched_ms, r.sift_matched_ms, r.sift_unmatched_ms);
    out << line;
  }
  out.close();
  if (!out) return NotFoundError("cannot write " + file);
  return Status::Ok();
}

void PrintFig6(const EvalArgs& args, const std::vector<Fig6Row>& rows) {
  if (args.json) {
    JsonWriter json;
    json.BeginObject().Key("sequence").String(args.sequence).Key("rows").BeginArray();
    for (const Fig6Row& r : rows) {
      json.BeginObject().Key("size").Integer(r.size);
      json.Key("matched_frame").Integer(r.matched_frame).Key("unmatched_frame").Integer(r.unmatched_frame);
      json.Key("ours_matched_ms").Number(r.ours_matched_ms).Key("ours_unmatched_ms").Number(r.ours_unmatched_ms);
      json.Key("sift_matched_ms").Number(r.sift_matched_ms).Key("sift_unmatched_ms").Number(r.sift_unmatched_ms);
      json.Key("ours_matched_top").Integer(r.ours_matched_top).Key("ours_unmatched_top").Integer(r.ours_unmatched_top);
      json.Key("sift_matched_top").Integer(r.sift_matched_top).Key("sift_unmatched_top").Integer(r.sift_unmatched_top);
      json.EndObject();
    }
    json.EndArray().EndObject();
    std::cout << json.str() << "\n";
    return;
  }
  // Each time is followed by the frame the query ranked first ("-" for none).
  std::printf("%5s %7s %9s %16s %16s %16s %16s\n", "size", "matched", "unmatched", "ours_matched",
              "ours_unmatched", "sift_matched", "sift_unmatched");
  const auto cell = [](double ms, int top) {
    return Format("%.2fms", ms) + (top >= 0 ? " ->" + std::to_string(top) : std::string(" ->-"));
  };
  for (const Fig6Row& r : rows) {
    std::printf("%5d %7d %9d %16s %16s %16s %16s\n", r.size, r.matched_frame, r.unmatched_frame,
                cell(r.ours_matched_ms, r.ours_matched_top).c_str(),
                cell(r.ours_unmatched_ms, r.ours_unmatched_top).c_str(),
                cell(r.sift_matched_ms, r.sift_matched_top).c_str(),
                cell(r.sift_unmatched_ms, r.sift_unmatched_top).c_str());
  }
  std::printf("wrote %s.csv and %s.png\n", args.fig6.c_str(), args.fig6.c_str());
}

int RunFig6(const EvalArgs& args, const Inputs& in) {
  const std::vector<int> sizes = UsableSizes(args.sizes, in.frames.size());
  if (sizes.empty()) return Fail("no --sizes below the sequence's " + std::to_string(in.frames.size()) + " frames");
  // Opened before the measurements so that a bad PREFIX fails now (the PNG
  // goes beside it).
  const std::string csv = args.fig6 + ".csv";
  std::ofstream csv_out(csv);
  if (!csv_out) return Fail("cannot write " + csv);
  Fig6Runner runner(args, in);
  std::vector<Fig6Row> rows;
  ProgressBar bar("fig6", static_cast<long>(sizes.size()));
  for (int size : sizes) {
    Result<Fig6Row> row = runner.Measure(size);
    if (!row.ok()) {
      bar.Finish();
      return Fail(row.status().message());
    }
    rows.push_back(*row);
    bar.Update(static_cast<long>(rows.size()));
  }
  bar.Finish();
  if (Status s = WriteFig6Csv(csv, csv_out, rows); !s.ok()) return Fail(s.message());
  if (Status s = WriteFig6Png(args.fig6 + ".png", rows); !s.ok()) return Fail(s.message());
  PrintFig6(args, rows);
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
  Result<Inputs> in = LoadInputs(args);
  if (!in.ok()) return Fail(in.status().message());
  return args.fig6.empty() ? RunSequence(args, *in) : RunFig6(args, *in);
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
  command->add_option("--baseline", args->baseline, "also run the full-SIFT database (sift-db) on the same frames")
      ->check(CLI::IsMember({kBaselineSiftDb}));
  CLI::Option* fig6 = command->add_option(
      "--fig6", args->fig6, "measure query time against database size instead: write PREFIX.csv and PREFIX.png");
  command->add_option("--sizes", args->sizes, "database sizes (frames) for --fig6")
      ->delimiter(',')
      ->check(CLI::PositiveNumber)
      ->needs(fig6)
      ->capture_default_str();
  fig6->excludes(detections);
  args->pipeline.Register(*command);
  args->database.Register(*command);
  command->callback([args, &exit_code] { exit_code = RunEval(*args); });
}

}  // namespace placerec::cli
