// placerec forget [--robot ID] [--from TIME] [--until TIME] --yes: deletes
// stored scenes for good (ForgetScenes, an operator's token): a robot's
// (decommissioned), those captured in [--from, --until) (a map rebuilt
// after a refurbishment), or a robot's in that range; with them every loop
// they were an end of. Without --yes nothing is sent.
#include <cstdint>
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>

#include "clients/commands.h"
#include "clients/grpc_client.h"
#include "clients/json_writer.h"
#include "clients/time_text.h"
#include "placerec/v1/placerec.grpc.pb.h"

namespace placerec::cli {
namespace {

struct ForgetArgs {
  ConnectionFlags connection;
  std::string robot;
  std::string from;
  std::string until;
  bool yes = false;
};

// A --from/--until value into the request; false after a message when it does not parse.
bool SetTime(const char* flag, const std::string& text, placerec::v1::ForgetScenesRequest& request, bool from) {
  if (text.empty()) return true;
  Result<std::int64_t> time = ParseTimeUs(text);
  if (!time.ok()) {
    std::cerr << "placerec forget: " << flag << ": " << time.status().message() << "\n";
    return false;
  }
  if (from) {
    request.set_from_capture_time_us(*time);
  } else {
    request.set_until_capture_time_us(*time);
  }
  return true;
}

int RunForget(const ForgetArgs& args) {
  if (args.robot.empty() && args.from.empty() && args.until.empty()) {
    std::cerr << "placerec forget: give --robot, --from/--until or both (forget never deletes every scene)\n";
    return kExitUsage;
  }
  placerec::v1::ForgetScenesRequest request;
  request.set_robot_id(args.robot);
  if (!SetTime("--from", args.from, request, true) || !SetTime("--until", args.until, request, false)) {
    return kExitUsage;
  }
  if (!args.yes) {
    std::cerr << "placerec forget: this deletes the scenes and their loops for good; add --yes to do it\n";
    return kExitUsage;
  }
  Result<Connection> server = Connection::Open(args.connection);
  if (!server.ok()) return ReportOpenFailure(server.status());
  const auto stub = placerec::v1::PlaceRecognition::NewStub(server->channel());
  grpc::ClientContext context;
  server->PrepareCall(context);
  placerec::v1::ForgetScenesResponse response;
  const grpc::Status status = stub->ForgetScenes(&context, request, &response);
  if (!status.ok()) return ReportRpcFailure(*server, status);
  if (server->json()) {
    JsonWriter json;
    json.BeginObject()
        .Key("scenes").Integer(response.scenes())
        .Key("loops").Integer(response.loops())
        .Key("rehearsed_frames").Integer(response.rehearsed_frames())
        .Key("descriptor_bytes").Integer(response.descriptor_bytes())
        .EndObject();
    std::cout << json.str() << "\n";
  } else {
    std::printf("forgot %lld scenes, %lld loops, %lld rehearsed frames (%.1f MB of descriptors freed for reuse)\n",
                static_cast<long long>(response.scenes()), static_cast<long long>(response.loops()),
                static_cast<long long>(response.rehearsed_frames()),
                static_cast<double>(response.descriptor_bytes()) / 1e6);
  }
  return kExitOk;
}

}  // namespace

void AddForgetCommand(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<ForgetArgs>();
  CLI::App* command = app.add_subcommand(
      "forget", "Delete stored scenes for good: a robot's, a capture time range, or both (ForgetScenes)");
  command->add_option("--robot", args->robot, "the robot whose scenes go");
  command->add_option("--from", args->from, "captured at or after this time (seconds since the epoch or ISO-8601)");
  command->add_option("--until", args->until, "captured before this time");
  command->add_flag("--yes", args->yes, "do it: without this flag nothing is sent");
  args->connection.Register(*command);
  command->callback(
      [args, &exit_code] { exit_code = RunCatching("placerec forget", [&] { return RunForget(*args); }); });
}

}  // namespace placerec::cli
