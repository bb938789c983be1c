// placerec-bench-index: the ceiling of one map's index server (issue 16,
// item 5). The frames' descriptions arrive ready, as an extractor pool
// answers them, and the real frame path decides, commits (SQLite,
// synchronous FULL, thumbnails) and applies them: robots' frames through
// FrameProcessor with its decider threads, each description parsed from its
// wire bytes and checked (convert.h FromProto) as the remote extractor does.
// Also the bytes between the tiers per frame.
//
//   placerec-bench-index [--sequence FILE] [--robots 8] [--frames 2000] [--runs 3] [--dir /tmp]
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include <condition_variable>
#include <cstdio>
#include <filesystem>
#include <mutex>

#include "core/sequence.h"
#include "server/convert.h"
#include "server/frame_processor.h"
#include "tests/bench/bench_support.h"

namespace placerec::bench {
namespace {

namespace fs = std::filesystem;
using server::Clock;

// The photos' descriptions as an extractor answers them, serialized.
struct ReadyAnswers {
  std::vector<std::string> wire;   // DescribeResponse bytes, by photo
  std::vector<double> request_bytes;
  std::vector<double> response_bytes;
  std::vector<double> keypoints;
  std::vector<double> check_ms;    // parse + FromProto, thread CPU
};

// The index server's bounds with the default pipeline options.
server::DescriptionLimits Limits(const ThumbnailOptions* thumbnail) {
  const PipelineOptions pipeline;
  return {pipeline.max_analysis_side, pipeline.max_analysis_pixels, thumbnail};
}

// Hands out the ready answer named by the "image" (the photo's index).
class ReadyExtractor final : public server::SceneExtractor {
 public:
  explicit ReadyExtractor(const ReadyAnswers& answers) : answers_(answers) {}
  Result<server::Extraction> Extract(std::string_view image, const ThumbnailOptions* thumbnail,
                                     Clock::time_point /*deadline*/) override {
    v1::DescribeResponse response;
    if (!response.ParseFromString(answers_.wire.at(std::stoul(std::string(image))))) {
      return InternalError("unparsable answer");
    }
    return server::FromProto(response, Limits(thumbnail));
  }

 private:
  const ReadyAnswers& answers_;
};

Result<ReadyAnswers> Prepare(const std::vector<SequenceFrame>& frames) {
  server::PipelineExtractor extractor{PipelineOptions{}};
  const ThumbnailOptions thumbnail;
  ReadyAnswers answers;
  for (const SequenceFrame& frame : frames) {
    const std::vector<std::uint8_t> bytes = ReadBytes(frame.path);
    const std::string image(bytes.begin(), bytes.end());
    Result<server::Extraction> extraction = extractor.Extract(image, &thumbnail, {});
    if (!extraction.ok()) return extraction.status();
    v1::DescribeRequest request;
    request.set_image(image);
    request.set_thumbnail_side(thumbnail.max_side);
    v1::DescribeResponse response;
    server::ToProto(*extraction, &response);
    answers.wire.push_back(response.SerializeAsString());
    answers.request_bytes.push_back(static_cast<double>(request.ByteSizeLong()));
    answers.response_bytes.push_back(static_cast<double>(response.ByteSizeLong()));
    answers.keypoints.push_back(extraction->scene.sift_total);
    answers.check_ms.push_back(ThreadCpuMsOf([&] {
      v1::DescribeResponse parsed;
      parsed.ParseFromString(answers.wire.back());
      (void)server::FromProto(parsed, Limits(&thumbnail));
    }));
  }
  return answers;
}

struct RunFigures {
  double frames_per_s = 0.0;
  std::vector<double> block_rates;  // frames/s of each block of frames answered
  std::vector<double> decide_ms, store_ms;
  int failed = 0, loops = 0, rehearsed = 0;
};

// Up to the processor's capacity in flight, robots' frames in turn, each
// robot's capture times 5 s apart, cycling through the photos from its own offset.
Result<RunFigures> Feed(const ReadyAnswers& answers, int robots, int frames, int block, const fs::path& db) {
  SqliteStoreOptions store_options;
  store_options.path = db.string();
  Result<std::unique_ptr<Store>> store = OpenSqliteStore(store_options);
  if (!store.ok()) return store.status();
  PlaceDatabase database{PlaceDatabaseOptions{}};
  server::FrameProcessorOptions options;
  server::FrameProcessor processor(options, database, **store, {}, [&answers] {
    return std::make_unique<ReadyExtractor>(answers);
  });
  std::mutex mutex;
  std::condition_variable answered;
  int done = 0;  // guarded by mutex
  RunFigures figures;
  std::vector<Clock::time_point> block_ends;
  const Clock::time_point start = Clock::now();
  const auto on_answer = [&](Result<server::FrameOutcome> outcome) {
    std::lock_guard lock(mutex);
    if (outcome.ok()) {
      figures.decide_ms.push_back(outcome->timings.decide_ms);
      figures.store_ms.push_back(outcome->timings.store_ms);
      figures.loops += static_cast<int>(outcome->loops.size());
      figures.rehearsed += outcome->rehearsed;
    } else {
      ++figures.failed;
    }
    if (++done % block == 0) block_ends.push_back(Clock::now());
    answered.notify_all();
  };
  const std::size_t photos = answers.wire.size();
  for (int k = 0; k < frames; ++k) {
    const int robot = k % robots;
    const int nth = k / robots;
    server::FrameRequest request;
    request.robot = RobotId{"bench-" + std::to_string(robot)};
    request.capture_time = 5.0 * nth;
    request.image = std::to_string((static_cast<std::size_t>(robot) * photos / robots + nth) % photos);
    for (;;) {
      server::FrameRequest attempt = request;
      if (processor.SubmitFrame(std::move(attempt), on_answer).ok()) break;
      std::unique_lock lock(mutex);
      answered.wait_for(lock, std::chrono::milliseconds(5));  // full, or the robot at its cap
    }
  }
  {
    std::unique_lock lock(mutex);
    answered.wait(lock, [&] { return done == frames; });
  }
  const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
  processor.Shutdown(Clock::now());
  figures.frames_per_s = frames / seconds;
  Clock::time_point previous = start;
  for (const Clock::time_point end : block_ends) {
    figures.block_rates.push_back(block / std::chrono::duration<double>(end - previous).count());
    previous = end;
  }
  return figures;
}

int Main(int argc, char** argv) {
  std::string sequence = DefaultDataDir() + "/strecha-768/tour/sequence.txt";
  int robots = 8, frames = 2000, runs = 3, block = 500;
  std::string dir = fs::temp_directory_path().string();
  CLI::App app{"placerec-bench-index: frames/s one index server decides and commits from ready descriptions"};
  app.add_option("--sequence", sequence, "The photos (a sequence.txt)")->capture_default_str();
  app.add_option("--robots", robots, "Robots whose frames interleave")->capture_default_str();
  app.add_option("--frames", frames, "Frames a run")->capture_default_str();
  app.add_option("--runs", runs, "Runs, each on a fresh database; the median is reported")->capture_default_str();
  app.add_option("--block", block, "Frames per reported block")->capture_default_str();
  app.add_option("--dir", dir, "Folder for the runs' databases")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  spdlog::set_level(spdlog::level::warn);  // the store's start-up lines, once a run
  Result<std::vector<SequenceFrame>> photos = ReadSequence(sequence);
  if (!photos.ok() || photos->empty()) {
    std::fprintf(stderr, "cannot read %s\n", sequence.c_str());
    return 1;
  }
  Result<ReadyAnswers> answers = Prepare(*photos);
  if (!answers.ok()) {
    std::fprintf(stderr, "%s\n", answers.status().ToString().c_str());
    return 1;
  }
  std::printf("%zu photos: keypoints median %.0f; bytes a frame between the tiers: request median %.0f, answer "
              "median %.0f (p95 %.0f); parse + check of an answer %.2f ms (thread CPU)\n",
              photos->size(), Median(answers->keypoints), Median(answers->request_bytes),
              Median(answers->response_bytes), Quantile(answers->response_bytes, 0.95), Median(answers->check_ms));
  std::vector<double> rates;
  for (int run = 0; run < runs; ++run) {
    const fs::path db = fs::path(dir) / ("placerec-bench-index-" + std::to_string(::getpid()) + ".db");
    Result<RunFigures> figures = Feed(*answers, robots, frames, block, db);
    for (const char* suffix : {"", "-wal", "-shm", "-descriptors"}) fs::remove(db.string() + suffix);
    if (!figures.ok()) {
      std::fprintf(stderr, "%s\n", figures.status().ToString().c_str());
      return 1;
    }
    std::printf("run %d: %d frames of %d robots, %.1f frames/s decided and committed (%d loops, %d rehearsed, %d "
                "failed); decide median %.1f ms, commit wait median %.1f ms; frames/s by block of %d:",
                run + 1, frames, robots, figures->frames_per_s, figures->loops, figures->rehearsed, figures->failed,
                Median(figures->decide_ms), Median(figures->store_ms), block);
    for (const double r : figures->block_rates) std::printf(" %.1f", r);
    std::printf("\n");
    rates.push_back(figures->frames_per_s);
  }
  std::printf("median of %d runs: %.1f frames/s\n", runs, Median(rates));
  return 0;
}

}  // namespace
}  // namespace placerec::bench

int main(int argc, char** argv) { return placerec::bench::Main(argc, argv); }
