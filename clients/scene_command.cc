// placerec scene ID [--thumbnail OUT.jpg]: one stored scene, its metadata and
// salient objects (GetScene); --thumbnail saves the stored JPEG.
#include <cstdint>
#include <cstdio>
#include <iostream>
#include <memory>

#include "clients/commands.h"
#include "clients/file_io.h"
#include "clients/grpc_client.h"
#include "clients/json_writer.h"
#include "clients/proto_output.h"
#include "clients/time_text.h"
#include "placerec/v1/placerec.grpc.pb.h"

namespace placerec::cli {
namespace {

struct SceneArgs {
  ConnectionFlags connection;
  std::int64_t scene_id = 0;
  std::string thumbnail;
};

void PrintText(const placerec::v1::GetSceneResponse& s) {
  std::printf("scene %lld: robot %s, captured %s, received %s, %dx%d\n", static_cast<long long>(s.scene_id()),
              SanitizeForTerminal(s.robot_id(), 64).c_str(), FormatTimeUs(s.capture_time_us()).c_str(),
              FormatTimeUs(s.receive_time_us()).c_str(), s.width(), s.height());
  std::printf("  SIFT keypoints %d, stored descriptors %d, %d salient objects\n", s.sift_keypoints(),
              s.stored_descriptors(), s.objects_size());
  if (s.weight() > 1) {
    std::printf("  seen in %d frames (%d rehearsed into it), last %s\n", s.weight(), s.weight() - 1,
                FormatTimeUs(s.last_seen_us()).c_str());
  }
  if (s.objects_size() == 0) return;
  std::printf("  %3s  %-20s %9s %8s %5s  %s\n", "#", "box (x,y wxh)", "area", "saliency", "SIFT", "landmark");
  for (const placerec::v1::SceneObject& o : s.objects()) {
    char box[48];
    std::snprintf(box, sizeof box, "%d,%d %dx%d", o.box().x(), o.box().y(), o.box().width(),
                  o.box().height());
    std::string landmark = "-";
    if (o.index_object()) {
      landmark =
          "scene " + std::to_string(o.landmark_scene_id()) + " object " + std::to_string(o.landmark_object());
    }
    std::printf("  %3d  %-20s %9.0f %8.3f %5d  %s\n", o.index(), box, o.area(), o.saliency(), o.sift_count(),
                landmark.c_str());
  }
}

int RunScene(const SceneArgs& args) {
  Result<Connection> server = Connection::Open(args.connection);
  if (!server.ok()) return ReportOpenFailure(server.status());
  const auto stub = placerec::v1::PlaceRecognition::NewStub(server->channel());
  grpc::ClientContext context;
  server->PrepareCall(context);
  placerec::v1::GetSceneRequest request;
  request.set_scene_id(args.scene_id);
  request.set_include_thumbnail(!args.thumbnail.empty());
  placerec::v1::GetSceneResponse scene;
  const grpc::Status status = stub->GetScene(&context, request, &scene);
  if (!status.ok()) return ReportRpcFailure(*server, status);
  if (server->json()) {
    JsonWriter json;
    WriteScene(json, scene);
    std::cout << json.str() << "\n";
  } else {
    PrintText(scene);
  }
  if (args.thumbnail.empty()) return kExitOk;
  if (scene.thumbnail_jpeg().empty()) {
    std::cerr << "placerec scene: scene " << args.scene_id << " has no stored thumbnail\n";
    return kExitFailure;
  }
  if (Status s = WriteFileBytes(args.thumbnail, scene.thumbnail_jpeg()); !s.ok()) {
    std::cerr << "placerec scene: " << s.message() << "\n";
    return kExitFailure;
  }
  return kExitOk;
}

}  // namespace

void AddSceneCommand(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<SceneArgs>();
  CLI::App* command =
      app.add_subcommand("scene", "One stored scene: metadata and salient objects (GetScene)");
  command->add_option("ID", args->scene_id, "the scene id")->required()->check(CLI::PositiveNumber);
  command->add_option("--thumbnail", args->thumbnail, "save the scene's stored JPEG thumbnail here");
  args->connection.Register(*command);
  command->callback(
      [args, &exit_code] { exit_code = RunCatching("placerec scene", [&] { return RunScene(*args); }); });
}

}  // namespace placerec::cli
