#include "clients/eval_fig6.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <optional>
#include <unordered_map>

#include "clients/commands.h"
#include "clients/fig6_plot.h"
#include "clients/json_writer.h"
#include "clients/progress_bar.h"
#include "clients/eval_report.h"

namespace placerec::cli {
namespace {

constexpr int kFig6Repeats = 5;    // "median of 5 repeats"
constexpr int kQueryResults = 10;  // loops asked of either database per query

using Clock = std::chrono::steady_clock;

double MsSince(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

int Fail(const std::string& message) {
  std::cerr << "placerec eval: " << message << "\n";
  return kExitFailure;
}

std::string Format(const char* format, double a) {
  char text[64];
  std::snprintf(text, sizeof text, format, a);
  return text;
}

// One query frame's medians and top results in both databases.
struct QueryTiming {
  double ours_ms = 0.0;
  double sift_ms = 0.0;
  int ours_top = -1;
  int sift_top = -1;
};

class Fig6Runner {
 public:
  Fig6Runner(const EvalInputs& in, const PipelineOptions& pipeline, const PlaceDatabaseOptions& ours,
             const SiftDatabaseOptions& sift)
      : in_(in), pipeline_(pipeline), ours_(ours), sift_(sift), described_(in.frames.size()) {}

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
  Result<const SceneDescription*> Get(int position) {
    std::optional<SceneDescription>& slot = described_[static_cast<std::size_t>(position)];
    if (slot) return &*slot;
    const SequenceFrame& frame = in_.frames[static_cast<std::size_t>(position)];
    Result<std::vector<std::uint8_t>> bytes = ReadFrameBytes(frame);
    if (!bytes.ok()) return bytes.status();
    Result<SceneDescription> scene = pipeline_.DescribeEncoded(*bytes);
    if (!scene.ok()) return FrameError(frame, scene.status());
    // Kept for every frame: drop what neither database reads.
    scene->superpixel_labels.release();
    for (SalientObject& o : scene->salient_objects) o.contour.clear();
    slot = std::move(*scene);
    return &*slot;
  }

  Status Add(int position) {
    Result<const SceneDescription*> d = Get(position);
    if (!d.ok()) return d.status();
    const SequenceFrame& frame = in_.frames[static_cast<std::size_t>(position)];
    Result<Decision> decision = ours_.Decide(**d, frame.robot, frame.time);
    if (!decision.ok()) return FrameError(frame, decision.status());
    ours_.Apply(*decision);
    ours_frame_of_[decision->scene.id.value] = frame.index;
    const SceneId sift_id{position + 1};
    sift_frame_of_[sift_id.value] = frame.index;
    return sift_.Add(sift_id, frame.robot, frame.time, (*d)->descriptors);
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
    Result<const SceneDescription*> d = Get(position);
    if (!d.ok()) return d.status();
    const SceneDescription& scene = **d;
    QueryTiming timing;
    Result<std::vector<Loop>> sift_loops = sift_.Query(scene.descriptors, kQueryResults);
    if (!sift_loops.ok()) return sift_loops.status();
    timing.sift_top = TopFrame(*sift_loops, sift_frame_of_);
    Result<std::vector<Loop>> ours_loops = ours_.Query(scene, kQueryResults);
    if (!ours_loops.ok()) return ours_loops.status();
    timing.ours_top = TopFrame(*ours_loops, ours_frame_of_);
    std::vector<double> ours_times, sift_times;
    for (int i = 0; i < kFig6Repeats; ++i) {
      Clock::time_point start = Clock::now();
      if (Result<std::vector<Loop>> r = ours_.Query(scene, kQueryResults); !r.ok()) return r.status();
      ours_times.push_back(MsSince(start));
      start = Clock::now();
      if (Result<std::vector<Loop>> r = sift_.Query(scene.descriptors, kQueryResults); !r.ok()) return r.status();
      sift_times.push_back(MsSince(start));
    }
    timing.ours_ms = Median(ours_times);
    timing.sift_ms = Median(sift_times);
    return timing;
  }

  const EvalInputs& in_;
  Pipeline pipeline_;
  PlaceDatabase ours_;
  SiftDatabase sift_;
  std::vector<std::optional<SceneDescription>> described_;  // by sequence position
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

void PrintFig6(const Fig6Request& request, const std::vector<Fig6Row>& rows) {
  if (request.json) {
    JsonWriter json;
    json.BeginObject().Key("sequence").String(request.sequence).Key("rows").BeginArray();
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
  std::printf("wrote %s.csv and %s.png\n", request.prefix.c_str(), request.prefix.c_str());
}

}  // namespace

int RunFig6(const Fig6Request& request, const EvalInputs& in, const PipelineOptions& pipeline,
            const PlaceDatabaseOptions& ours, const SiftDatabaseOptions& sift) {
  const std::vector<int> sizes = UsableSizes(request.sizes, in.frames.size());
  if (sizes.empty()) return Fail("no --sizes below the sequence's " + std::to_string(in.frames.size()) + " frames");
  // Opened before the measurements so that a bad PREFIX fails now (the PNG
  // goes beside it).
  const std::string csv = request.prefix + ".csv";
  std::ofstream csv_out(csv);
  if (!csv_out) return Fail("cannot write " + csv);
  Fig6Runner runner(in, pipeline, ours, sift);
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
  if (Status s = WriteFig6Png(request.prefix + ".png", rows); !s.ok()) return Fail(s.message());
  PrintFig6(request, rows);
  return kExitOk;
}

}  // namespace placerec::cli
