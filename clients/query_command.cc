// placerec query IMAGE [--max-results N]: the ranked candidate places for a
// photo (QueryPlace); the server stores nothing.
#include <cstdio>
#include <iostream>
#include <memory>

#include "clients/commands.h"
#include "clients/file_io.h"
#include "clients/grpc_client.h"
#include "clients/json_writer.h"
#include "clients/proto_output.h"
#include "placerec/v1/placerec.grpc.pb.h"

namespace placerec::cli {
namespace {

struct QueryArgs {
  ConnectionFlags connection;
  std::string image;
  int max_results = 10;
};

void PrintJson(const std::string& image, const placerec::v1::QueryPlaceResponse& response) {
  JsonWriter json;
  json.BeginObject();
  json.Key("image").String(image);
  json.Key("candidates").BeginArray();
  for (const placerec::v1::LoopMatch& candidate : response.candidates()) WriteLoopMatch(json, candidate);
  json.EndArray();
  json.Key("counts");
  WriteCounts(json, response.counts());
  json.Key("timings_ms");
  WriteTimings(json, response.timings());
  json.EndObject();
  std::cout << json.str() << "\n";
}

void PrintText(const std::string& image, const placerec::v1::QueryPlaceResponse& response) {
  std::printf("%s: %d candidate places (%d SIFT keypoints, %d salient objects, %.0f ms on the server)\n",
              image.c_str(), response.candidates_size(), response.counts().sift_keypoints(),
              response.counts().salient_objects(), response.timings().total_ms());
  int rank = 0;
  for (const placerec::v1::LoopMatch& candidate : response.candidates()) {
    std::printf("  %2d. %s\n", ++rank, DescribeLoopMatch(candidate).c_str());
  }
}

int RunQuery(const QueryArgs& args) {
  Result<std::string> bytes = ReadFileBytes(args.image);
  if (!bytes.ok()) {
    std::cerr << "placerec query: " << bytes.status().message() << "\n";
    return kExitFailure;
  }
  Result<Connection> server = Connection::Open(args.connection);
  if (!server.ok()) return ReportOpenFailure(server.status());
  const auto stub = placerec::v1::PlaceRecognition::NewStub(server->channel());
  grpc::ClientContext context;
  server->PrepareCall(context);
  placerec::v1::QueryPlaceRequest request;
  request.set_image(std::move(*bytes));
  request.set_max_results(args.max_results);
  placerec::v1::QueryPlaceResponse response;
  const grpc::Status status = stub->QueryPlace(&context, request, &response);
  if (!status.ok()) return ReportRpcFailure(*server, status);
  if (server->json()) {
    PrintJson(args.image, response);
  } else {
    PrintText(args.image, response);
  }
  return kExitOk;
}

}  // namespace

void AddQueryCommand(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<QueryArgs>();
  CLI::App* command =
      app.add_subcommand("query", "The ranked candidate places for a photo (QueryPlace; stores nothing)");
  command->add_option("IMAGE", args->image, "the photo (JPEG or PNG)")->required()->check(CLI::ExistingFile);
  command->add_option("--max-results", args->max_results, "how many candidates, 1-100")
      ->check(CLI::Range(1, 100))
      ->capture_default_str();
  args->connection.Register(*command);
  command->callback(
      [args, &exit_code] { exit_code = RunCatching("placerec query", [&] { return RunQuery(*args); }); });
}

}  // namespace placerec::cli
