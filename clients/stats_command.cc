// placerec stats: what the server holds and how long it has run (GetStats).
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>

#include "clients/commands.h"
#include "clients/grpc_client.h"
#include "clients/json_writer.h"
#include "clients/progress_bar.h"
#include "clients/proto_output.h"
#include "placerec/v1/placerec.grpc.pb.h"

namespace placerec::cli {
namespace {

struct StatsArgs {
  ConnectionFlags connection;
};

void PrintText(const std::string& address, const placerec::v1::GetStatsResponse& s) {
  std::printf("server %s, map %s, version %s, up %s, %d worker threads, %d frames queued\n", address.c_str(),
              SanitizeForTerminal(s.map_id(), 64).c_str(), SanitizeForTerminal(s.version(), 64).c_str(),
              FormatDuration(s.uptime_s()).c_str(),
              s.worker_threads(), s.queued_frames());
  std::printf("  scenes          %10lld   robots      %6lld\n", static_cast<long long>(s.scenes()),
              static_cast<long long>(s.robots()));
  std::printf("  rehearsed frames %9lld\n", static_cast<long long>(s.rehearsed_frames()));
  std::printf("  loops           %10lld   landmarks   %6lld\n", static_cast<long long>(s.loops()),
              static_cast<long long>(s.landmarks()));
  std::printf("  objects         %10lld   index objects %4lld\n", static_cast<long long>(s.objects()),
              static_cast<long long>(s.index_objects()));
  std::printf("  descriptors     %10lld\n", static_cast<long long>(s.descriptors()));
  std::printf("  index memory    %10.1f MB\n", static_cast<double>(s.index_memory_bytes()) / 1e6);
  std::printf("  database        %10.1f MB   SQLite memory %6.1f MB\n", static_cast<double>(s.database_bytes()) / 1e6,
              static_cast<double>(s.sqlite_memory_bytes()) / 1e6);
  const placerec::v1::Retention& r = s.retention();
  const std::string max_scenes = r.max_scenes() > 0 ? std::to_string(r.max_scenes()) : "no limit";
  const std::string max_bytes = r.max_index_bytes() > 0 ? std::to_string(r.max_index_bytes() / 1000000) + " MB" : "no limit";
  std::printf("  retention: scenes %s, index %s; evicted %lld scenes in %lld batches, forgotten %lld, loops deleted "
              "%lld\n",
              max_scenes.c_str(), max_bytes.c_str(), static_cast<long long>(r.evicted_scenes()),
              static_cast<long long>(r.evictions()), static_cast<long long>(r.forgotten_scenes()),
              static_cast<long long>(r.deleted_loops()));
  std::printf("  limits: message %lld bytes, image side %d px, %lld pixels (%lld for PNG and progressive JPEG)\n",
              static_cast<long long>(s.limits().max_message_bytes()), s.limits().max_image_side(),
              static_cast<long long>(s.limits().max_image_pixels()),
              static_cast<long long>(s.limits().max_full_decode_pixels()));
}

int RunStats(const StatsArgs& args) {
  Result<Connection> server = Connection::Open(args.connection);
  if (!server.ok()) return ReportOpenFailure(server.status());
  const auto stub = placerec::v1::PlaceRecognition::NewStub(server->channel());
  grpc::ClientContext context;
  server->PrepareCall(context);
  placerec::v1::GetStatsResponse stats;
  const grpc::Status status = stub->GetStats(&context, placerec::v1::GetStatsRequest(), &stats);
  if (!status.ok()) return ReportRpcFailure(*server, status);
  if (server->json()) {
    JsonWriter json;
    WriteStats(json, stats);
    std::cout << json.str() << "\n";
  } else {
    PrintText(server->address(), stats);
  }
  return kExitOk;
}

}  // namespace

void AddStatsCommand(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<StatsArgs>();
  CLI::App* command = app.add_subcommand("stats", "What the server holds: scenes, loops, memory (GetStats)");
  args->connection.Register(*command);
  command->callback(
      [args, &exit_code] { exit_code = RunCatching("placerec stats", [&] { return RunStats(*args); }); });
}

}  // namespace placerec::cli
