#include "server/serving.h"

#include <filesystem>
#include <fstream>

#include <spdlog/spdlog.h>

#include <grpcpp/health_check_service_interface.h>
#include <grpcpp/server_builder.h>

#include "server/connection_limits.h"

namespace placerec::server {

sigset_t StopSignals() {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGTERM);
  sigaddset(&set, SIGINT);
  return set;
}

const char* WaitForStopSignal() {
  const sigset_t stop = StopSignals();
  int signal_number = 0;
  sigwait(&stop, &signal_number);
  return signal_number == SIGTERM ? "SIGTERM" : "SIGINT";
}

Status WritePortFile(const std::string& path, const std::string& address) {
  const std::string temporary = path + ".tmp";
  {
    std::ofstream out(temporary);
    out << address << "\n";
    if (!out) return InternalError("cannot write " + temporary);
  }
  std::error_code error;
  std::filesystem::rename(temporary, path, error);
  if (error) return InternalError("cannot rename " + temporary + ": " + error.message());
  return Status::Ok();
}

std::string BoundAddress(const std::string& listen, int port) {
  const std::size_t colon = listen.rfind(':');
  return (colon == std::string::npos ? listen : listen.substr(0, colon)) + ":" + std::to_string(port);
}

std::unique_ptr<grpc::Server> StartGrpcServer(const ServerOptions& options,
                                              const std::shared_ptr<grpc::ServerCredentials>& credentials,
                                              grpc::Service& service, int& port) {
  grpc::EnableDefaultHealthCheckService(true);
  grpc::ServerBuilder builder;
  builder.AddListeningPort(options.listen, credentials, &port);
  builder.SetMaxReceiveMessageSize(static_cast<int>(options.max_message_bytes));
  builder.SetMaxSendMessageSize(static_cast<int>(options.max_message_bytes));
  ApplyConnectionLimits(options.connection, builder);
  builder.RegisterService(&service);
  std::unique_ptr<grpc::Server> server = builder.BuildAndStart();
  if (server == nullptr || port == 0) {
    spdlog::critical("cannot listen on {}", options.listen);
    return nullptr;
  }
  return server;
}

void SetServing(grpc::Server& server, const char* service, bool serving) {
  grpc::HealthCheckServiceInterface* health = server.GetHealthCheckService();
  if (health == nullptr) return;
  health->SetServingStatus(serving);
  health->SetServingStatus(service, serving);
}

}  // namespace placerec::server
