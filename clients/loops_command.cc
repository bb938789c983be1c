// placerec loops [--robot ID] [--since TIME] [--until TIME] [--from-loop-id N]
// [--follow]: the stored loops, oldest first (ListLoops, every page); with
// --follow it then watches new ones live (WatchLoops) until Ctrl-C.
#include <algorithm>
#include <atomic>
#include <cstdint>
#include <iostream>
#include <memory>
#include <stop_token>
#include <thread>

#include "clients/commands.h"
#include "clients/grpc_client.h"
#include "clients/interrupt.h"
#include "clients/json_writer.h"
#include "clients/loop_listing.h"
#include "clients/proto_output.h"
#include "clients/time_text.h"
#include "placerec/v1/placerec.grpc.pb.h"

namespace placerec::cli {
namespace {

using placerec::v1::LoopEvent;

// Waiting before a reconnect: doubled after each failed attempt up to the cap,
// back to the first after a watch that delivered something.
constexpr auto kFirstBackoff = std::chrono::milliseconds(500);
constexpr auto kMaxBackoff = std::chrono::seconds(10);

struct LoopsArgs {
  ConnectionFlags connection;
  std::string robot;
  std::string since;
  std::string until;
  std::int64_t from_loop_id = 0;
  bool follow = false;
};

class LoopPrinter {
 public:
  explicit LoopPrinter(bool json) : json_(json) {}

  void Print(const LoopEvent& event) {
    if (json_) {
      JsonWriter json;
      WriteLoopEvent(json, event);
      std::cout << json.str() << std::endl;  // flushed: a follower may be piped into another tool
    } else {
      std::cout << DescribeLoopEvent(event) << std::endl;
    }
    ++printed_;
  }
  long printed() const { return printed_; }

 private:
  bool json_;
  long printed_ = 0;
};

// Prints what is stored after `from_loop_id`; last_id becomes the last id
// printed (or stays from_loop_id).
grpc::Status ListStored(placerec::v1::PlaceRecognition::Stub& stub, const Connection& server,
                        const placerec::v1::ListLoopsRequest& filter, std::int64_t from_loop_id,
                        LoopPrinter& printer, std::int64_t& last_id) {
  last_id = from_loop_id;
  return ForEachLoop(stub, server, filter, [&](const LoopEvent& event) {
    if (event.loop_id() <= from_loop_id) return true;
    printer.Print(event);
    last_id = std::max(last_id, event.loop_id());
    return true;
  });
}

// One WatchLoops call, cancelled when Ctrl-C arrives; updates last_id.
grpc::Status WatchOnce(placerec::v1::PlaceRecognition::Stub& stub, const Connection& server,
                       const std::string& robot, std::int64_t& last_id, LoopPrinter& printer) {
  grpc::ClientContext context;
  server.PrepareStream(context);
  placerec::v1::WatchLoopsRequest request;
  request.set_robot_id(robot);
  request.set_from_loop_id(last_id);
  const std::unique_ptr<grpc::ClientReader<LoopEvent>> reader = stub.WatchLoops(&context, request);
  // Read blocks; this thread turns Ctrl-C into a cancel so Read returns.
  std::jthread canceller([&context](const std::stop_token& stop) {
    while (!stop.stop_requested()) {
      if (Interrupted()) {
        context.TryCancel();
        return;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
  });
  LoopEvent event;
  while (reader->Read(&event)) {
    if (event.loop_id() <= last_id) continue;  // replayed after a reconnect
    printer.Print(event);
    last_id = event.loop_id();
  }
  const grpc::Status status = reader->Finish();
  canceller.request_stop();
  return status;
}

// Why a watch may end and be resumed: the watcher fell behind
// (RESOURCE_EXHAUSTED), the server is going or gone (UNAVAILABLE), or the
// server cancelled the call (CANCELLED: we cancel only on Ctrl-C, which is
// checked first), as a shutting-down server does to calls it just accepted.
bool Reconnectable(grpc::StatusCode code) {
  return code == grpc::StatusCode::RESOURCE_EXHAUSTED || code == grpc::StatusCode::UNAVAILABLE ||
         code == grpc::StatusCode::CANCELLED;
}

int Follow(placerec::v1::PlaceRecognition::Stub& stub, const Connection& server, const std::string& robot,
           std::int64_t last_id, LoopPrinter& printer) {
  CatchInterrupts();
  if (!server.json()) std::cerr << "placerec: following new loops (Ctrl-C to stop)\n";
  auto backoff = std::chrono::steady_clock::duration(kFirstBackoff);
  while (true) {
    const long before = printer.printed();
    const grpc::Status status = WatchOnce(stub, server, robot, last_id, printer);
    if (Interrupted()) return kExitOk;
    const grpc::StatusCode code = status.error_code();
    if (status.ok()) {
      std::cerr << "placerec: the server ended the watch\n";
      return kExitOk;
    }
    if (!Reconnectable(code)) return ReportRpcFailure(server, status);
    if (printer.printed() > before) backoff = kFirstBackoff;
    std::cerr << "placerec: watch ended (" << GrpcCodeName(static_cast<int>(code)) << ": "
              << SanitizeForTerminal(status.error_message(), 120) << "); reconnecting from loop " << last_id
              << "\n";
    if (SleepUnlessInterrupted(backoff)) return kExitOk;
    backoff = std::min<std::chrono::steady_clock::duration>(backoff * 2, kMaxBackoff);
  }
}

// A --since/--until value into microseconds (0 when not given); false after
// a message when it does not parse.
bool ParseTimeFlag(const char* flag, const std::string& text, std::int64_t& time_us) {
  time_us = 0;
  if (text.empty()) return true;
  Result<std::int64_t> time = ParseTimeUs(text);
  if (!time.ok()) {
    std::cerr << "placerec loops: " << flag << ": " << time.status().message() << "\n";
    return false;
  }
  time_us = *time;
  return true;
}

int RunLoops(const LoopsArgs& args) {
  if (args.follow && !args.until.empty()) {
    std::cerr << "placerec loops: --until cannot be used with --follow\n";
    return kExitUsage;
  }
  std::int64_t since_us = 0, until_us = 0;
  if (!ParseTimeFlag("--since", args.since, since_us) || !ParseTimeFlag("--until", args.until, until_us)) {
    return kExitUsage;
  }
  placerec::v1::ListLoopsRequest filter;
  filter.set_robot_id(args.robot);
  filter.set_since_us(since_us);
  filter.set_until_us(until_us);
  Result<Connection> server = Connection::Open(args.connection);
  if (!server.ok()) return ReportOpenFailure(server.status());
  const auto stub = placerec::v1::PlaceRecognition::NewStub(server->channel());
  LoopPrinter printer(server->json());
  std::int64_t last_id = 0;
  const grpc::Status status = ListStored(*stub, *server, filter, args.from_loop_id, printer, last_id);
  if (!status.ok()) return ReportRpcFailure(*server, status);
  if (args.follow) return Follow(*stub, *server, args.robot, last_id, printer);
  if (!server->json()) std::cout << printer.printed() << " loops" << std::endl;
  return kExitOk;
}

}  // namespace

void AddLoopsCommand(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<LoopsArgs>();
  CLI::App* command = app.add_subcommand(
      "loops", "List the loops found, oldest first (ListLoops); --follow then watches new ones (WatchLoops)");
  command->add_option("--robot", args->robot, "only loops where either scene is this robot's");
  command->add_option("--since", args->since,
                      "only loops found at or after TIME (seconds since the epoch or 2026-12-15T10:00:00Z)");
  command->add_option("--until", args->until, "only loops found before TIME");
  command->add_option("--from-loop-id", args->from_loop_id, "only loops with an id above N")
      ->check(CLI::NonNegativeNumber);
  command->add_flag("--follow", args->follow,
                    "after the list, print new loops as they are found until Ctrl-C (reconnects on its own)");
  args->connection.Register(*command);
  command->callback(
      [args, &exit_code] { exit_code = RunCatching("placerec loops", [&] { return RunLoops(*args); }); });
}

}  // namespace placerec::cli
