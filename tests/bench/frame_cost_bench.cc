// placerec-bench-frames: issue 17's per-frame cost bound measured on a real
// placerec-server (default options unless given after --): the answer time
// of the largest frames the limits accept (tests/test_frames.h, made here)
// against 640x480 frames of the same content, and the server's peak
// resident memory, first frame by frame and then with a burst of all of
// them at once from separate robots.
//
//   build/bin/placerec-bench-frames
//   build/bin/placerec-bench-frames --repeat 5 --burst-copies 2 -- --workers 2
//
// Answer time is the client's wall time of one SubmitImage (frames sent one
// at a time, so no queueing); "server" is the answer's timings.total_ms.
#include <chrono>
#include <cstdio>
#include <thread>

#include <CLI/CLI.hpp>

#include "tests/bench/bench_support.h"
#include "tests/server/server_test_support.h"
#include "tests/test_frames.h"

namespace placerec {
namespace {

using testing::FrameContent;
using testing::SyntheticFrame;

struct BenchArgs {
  int repeat = 5;        // answers timed per frame kind
  int burst_copies = 2;  // copies of every maximum-size frame sent at once
  std::vector<std::string> server_args;
};

struct Timed {
  double wall_ms = 0.0;
  double server_ms = 0.0;
  double decode_ms = 0.0;  // the server's decode, bring-down included
  double sift_ms = 0.0;
  bool ok = false;
};

double Mb(std::size_t kb) { return static_cast<double>(kb) / 1024.0; }

Timed Submit(v1::PlaceRecognition::Stub& stub, const SyntheticFrame& frame, const std::string& robot) {
  v1::SubmitImageRequest request;
  request.set_robot_id(robot);
  request.set_capture_time_us(1'000'000);
  request.set_image(std::string(frame.bytes.begin(), frame.bytes.end()));
  v1::SubmitImageResponse response;
  const auto start = std::chrono::steady_clock::now();
  const grpc::Status status = stub.SubmitImage(testing::ContextWithDeadline(300).get(), request, &response);
  Timed t;
  t.wall_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  t.server_ms = response.timings().total_ms();
  t.decode_ms = response.timings().decode_ms();
  t.sift_ms = response.timings().sift_ms();
  t.ok = status.ok();
  if (!t.ok) std::fprintf(stderr, "%s: %s\n", frame.name.c_str(), status.error_message().c_str());
  return t;
}

// Median wall and server times of `repeat` answers, each from a new robot.
Timed MedianOf(v1::PlaceRecognition::Stub& stub, const SyntheticFrame& frame, int repeat) {
  std::vector<Timed> answers;
  for (int r = 0; r < repeat; ++r) answers.push_back(Submit(stub, frame, frame.name + "-" + std::to_string(r)));
  const auto median = [&](double Timed::*field) {
    std::vector<double> values;
    for (const Timed& t : answers) values.push_back(t.*field);
    return bench::Median(values);
  };
  Timed result{median(&Timed::wall_ms), median(&Timed::server_ms), median(&Timed::decode_ms),
               median(&Timed::sift_ms), true};
  for (const Timed& t : answers) result.ok = result.ok && t.ok;
  return result;
}

// Which 640x480 frame (0 solid, 1 noise, 2 texture) has the content of `frame`: the ratio's reference.
std::size_t ReferenceIndex(const SyntheticFrame& frame) {
  if (frame.name.find("noise") != std::string::npos) return 1;
  return frame.name.find("texture") != std::string::npos ? 2 : 0;
}

void Burst(v1::PlaceRecognition::Stub& stub, const std::vector<SyntheticFrame>& frames, int copies) {
  std::vector<std::thread> robots;
  std::vector<Timed> answers(frames.size() * static_cast<std::size_t>(copies));
  for (std::size_t i = 0; i < answers.size(); ++i) {
    robots.emplace_back([&, i] { answers[i] = Submit(stub, frames[i % frames.size()], "burst-" + std::to_string(i)); });
  }
  for (std::thread& t : robots) t.join();
  int ok = 0;
  double slowest = 0.0;
  for (const Timed& t : answers) {
    ok += t.ok;
    slowest = std::max(slowest, t.wall_ms);
  }
  std::printf("\nburst: %zu maximum-size frames at once: %d answered OK, the last after %.0f ms\n", answers.size(),
              ok, slowest);
}

int Run(const BenchArgs& args) {
  testing::TempDir dir;
  testing::ServerProcess server;
  std::vector<std::string> server_args = {"--db", (dir.path() / "bench.db").string()};
  server_args.insert(server_args.end(), args.server_args.begin(), args.server_args.end());
  if (!server.Start(server_args)) {
    std::fprintf(stderr, "the server did not start:\n%s\n", server.log().c_str());
    return 1;
  }
  auto stub = testing::Connect(server.address());
  std::printf("server idle: %.0f MB resident\n\n", Mb(testing::ProcessMemoryKb(server.pid(), "VmRSS")));
  const std::vector<SyntheticFrame> small = {testing::MakeFrame({640, 480}, FrameContent::kSolid, ".jpg"),
                                             testing::MakeFrame({640, 480}, FrameContent::kNoise, ".jpg"),
                                             testing::MakeFrame({640, 480}, FrameContent::kTexture, ".jpg")};
  std::vector<double> reference_ms;
  std::printf("| frame | bytes | answer ms (median of %d) | x 640x480 | server: total | decode | SIFT | "
              "server peak MB so far |\n",
              args.repeat);
  std::printf("| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |\n");
  const auto row = [&](const SyntheticFrame& frame, const Timed& t, double ratio) {
    std::printf("| %s | %zu | %.0f%s | %.2f | %.0f | %.0f | %.0f | %.0f |\n", frame.name.c_str(), frame.bytes.size(),
                t.wall_ms, t.ok ? "" : " (errors)", ratio, t.server_ms, t.decode_ms, t.sift_ms,
                Mb(testing::ProcessMemoryKb(server.pid(), "VmHWM")));
    std::fflush(stdout);
  };
  for (const SyntheticFrame& frame : small) {
    const Timed t = MedianOf(*stub, frame, args.repeat);
    reference_ms.push_back(t.wall_ms);
    row(frame, t, 1.0);
  }
  const std::vector<SyntheticFrame> large = testing::MaxSizeFrames();
  for (const SyntheticFrame& frame : large) {
    const Timed t = MedianOf(*stub, frame, args.repeat);
    row(frame, t, t.wall_ms / reference_ms[ReferenceIndex(frame)]);
  }
  // Not among the maximum-size frames (the are solid colour and
  // noise): a PNG of photo-like content, the slowest to inflate a pixel.
  const SyntheticFrame texture = testing::MakeFrame({2898, 2898}, FrameContent::kTexture, ".png");
  const Timed t = MedianOf(*stub, texture, args.repeat);
  row(texture, t, t.wall_ms / reference_ms[ReferenceIndex(texture)]);
  Burst(*stub, large, args.burst_copies);
  std::printf("server peak resident: %.0f MB; resident after: %.0f MB\n",
              Mb(testing::ProcessMemoryKb(server.pid(), "VmHWM")),
              Mb(testing::ProcessMemoryKb(server.pid(), "VmRSS")));
  return server.Terminate() == 0 ? 0 : 1;
}

}  // namespace
}  // namespace placerec

int main(int argc, char** argv) {
  placerec::BenchArgs args;
  CLI::App app{"placerec-bench-frames: answer time and server memory of maximum-size frames"};
  app.add_option("--repeat", args.repeat, "answers timed per frame kind")->capture_default_str();
  app.add_option("--burst-copies", args.burst_copies, "copies of every maximum-size frame sent at once")
      ->capture_default_str();
  app.add_option("server_args", args.server_args, "placerec-server options, after --");
  CLI11_PARSE(app, argc, argv);
  return placerec::Run(args);
}
