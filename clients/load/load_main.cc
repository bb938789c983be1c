// placerec-load: a load generator for placerec-server. N simulated robots
// (load-0 .. load-N-1) send the frames of a sequence round and round, open
// loop at a rate or closed loop as fast as answered, for a bounded time or
// number of frames; it reports the accepted rate, the latency percentiles of
// the accepted frames, the counts by status code and the server's GetStats
// before and after. Exit 0 when frames were accepted, 1 when none was or the
// server could not be reached, 2 on a wrong command line.
#include <CLI/CLI.hpp>
#include <iostream>
#include <thread>
#include <vector>

#include "clients/commands.h"
#include "clients/file_io.h"
#include "clients/grpc_client.h"
#include "clients/interrupt.h"
#include "clients/load/load_options.h"
#include "clients/load/load_report.h"
#include "clients/load/robot_load.h"
#include "core/sequence.h"
#include "placerec/v1/placerec.grpc.pb.h"

namespace placerec::cli::load {
namespace {

constexpr const char* kProgram = "placerec-load";
// Lets every robot thread start before the first frame is due.
constexpr auto kStartDelay = std::chrono::milliseconds(200);

Result<std::vector<std::string>> ReadImages(const std::string& sequence) {
  Result<std::vector<SequenceFrame>> frames = ReadSequence(sequence);
  if (!frames.ok()) return frames.status();
  std::vector<std::string> images;
  for (const SequenceFrame& frame : *frames) {
    Result<std::string> bytes = ReadFileBytes(frame.path);
    if (!bytes.ok()) return bytes.status();
    images.push_back(std::move(*bytes));
  }
  if (images.empty()) return NotFoundError(sequence + " lists no frames");
  return images;
}

grpc::Status FetchStats(placerec::v1::PlaceRecognition::Stub& stub, const Connection& server,
                        placerec::v1::GetStatsResponse& stats) {
  grpc::ClientContext context;
  server.PrepareCall(context);
  return stub.GetStats(&context, placerec::v1::GetStatsRequest(), &stats);
}

RobotTally RunRobots(placerec::v1::PlaceRecognition::Stub& stub, const Connection& server,
                     const LoadOptions& options, const std::vector<std::string>& images,
                     std::chrono::steady_clock::time_point start) {
  std::vector<RobotTally> tallies(static_cast<std::size_t>(options.robots));
  {
    std::vector<std::jthread> robots;
    for (int i = 0; i < options.robots; ++i) {
      robots.emplace_back([&, i] {
        const RobotRun run{.index = i, .images = images, .start = start, .end = start + options.run_limit()};
        RobotTally& tally = tallies[static_cast<std::size_t>(i)];
        RunCatching(kProgram, [&] {
          tally = options.unary ? RunUnaryRobot(stub, server, options, run)
                                : RunStreamRobot(stub, server, options, run);
          return kExitOk;
        });
      });
    }
  }
  RobotTally total;
  for (const RobotTally& tally : tallies) total.Merge(tally);
  return total;
}

int RunLoad(const LoadOptions& options) {
  if (Status s = options.Validate(); !s.ok()) {
    std::cerr << kProgram << ": " << s.message() << "\n";
    return kExitUsage;
  }
  Result<std::vector<std::string>> images = ReadImages(options.sequence);
  if (!images.ok()) {
    std::cerr << kProgram << ": " << images.status().message() << "\n";
    return kExitFailure;
  }
  Result<Connection> server = Connection::Open(options.connection);
  if (!server.ok()) return ReportOpenFailure(server.status(), kProgram);
  const auto stub = placerec::v1::PlaceRecognition::NewStub(server->channel());
  placerec::v1::GetStatsResponse before;
  if (grpc::Status s = FetchStats(*stub, *server, before); !s.ok())
    return ReportRpcFailure(*server, s, kProgram);

  CatchInterrupts();  // Ctrl-C ends the run early; the report still prints
  const auto start = std::chrono::steady_clock::now() + kStartDelay;
  RobotTally total = RunRobots(*stub, *server, options, *images, start);
  const double elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  placerec::v1::GetStatsResponse after;
  const bool have_after = FetchStats(*stub, *server, after).ok();
  const LoadResult result{.options = options,
                          .images = static_cast<long>(images->size()),
                          .elapsed_s = elapsed_s,
                          .total = std::move(total),
                          .before = before,
                          .after = have_after ? std::optional(after) : std::nullopt};
  if (server->json()) {
    PrintJson(result);
  } else {
    PrintText(result);
  }
  return result.total.accepted > 0 ? kExitOk : kExitFailure;
}

}  // namespace
}  // namespace placerec::cli::load

int main(int argc, char** argv) {
  CLI::App app{"placerec-load: simulated robots streaming frames to a placerec-server"};
  placerec::cli::load::LoadOptions options;
  options.Register(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return placerec::cli::kExitUsage;
  }
  return placerec::cli::RunCatching("placerec-load", [&] { return placerec::cli::load::RunLoad(options); });
}
