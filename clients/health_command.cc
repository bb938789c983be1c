// placerec health: the server's grpc.health.v1 Check; exit 0 only when it
// answers SERVING (what docker/compose.yaml's health check runs).
#include <iostream>
#include <memory>

#include "clients/commands.h"
#include "clients/grpc_client.h"
#include "clients/json_writer.h"
#include "grpc/health/v1/health.grpc.pb.h"

namespace placerec::cli {
namespace {

struct HealthArgs {
  ConnectionFlags connection;
  std::string service;  // "" is the server as a whole
};

const char* ServingName(grpc::health::v1::HealthCheckResponse::ServingStatus status) {
  switch (status) {
    case grpc::health::v1::HealthCheckResponse::SERVING:
      return "SERVING";
    case grpc::health::v1::HealthCheckResponse::NOT_SERVING:
      return "NOT_SERVING";
    case grpc::health::v1::HealthCheckResponse::SERVICE_UNKNOWN:
      return "SERVICE_UNKNOWN";
    default:
      return "UNKNOWN";
  }
}

int RunHealth(const HealthArgs& args) {
  Result<Connection> server = Connection::Open(args.connection);
  if (!server.ok()) return ReportOpenFailure(server.status());
  const auto stub = grpc::health::v1::Health::NewStub(server->channel());
  grpc::ClientContext context;
  server->PrepareCall(context);
  grpc::health::v1::HealthCheckRequest request;
  request.set_service(args.service);
  grpc::health::v1::HealthCheckResponse response;
  const grpc::Status status = stub->Check(&context, request, &response);
  if (!status.ok()) return ReportRpcFailure(*server, status);
  const char* serving = ServingName(response.status());
  if (server->json()) {
    JsonWriter json;
    json.BeginObject().Key("service").String(args.service).Key("status").String(serving).EndObject();
    std::cout << json.str() << "\n";
  } else {
    std::cout << serving << "\n";
  }
  return response.status() == grpc::health::v1::HealthCheckResponse::SERVING ? kExitOk : kExitFailure;
}

}  // namespace

void AddHealthCommand(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<HealthArgs>();
  CLI::App* command = app.add_subcommand(
      "health", "Ask the server's health service (grpc.health.v1 Check); exit 0 only when SERVING");
  command->add_option("--service", args->service, "the service to ask about (default: the whole server)");
  args->connection.Register(*command);
  command->callback(
      [args, &exit_code] { exit_code = RunCatching("placerec health", [&] { return RunHealth(*args); }); });
}

}  // namespace placerec::cli
