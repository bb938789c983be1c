// placerec show-loop SCENE_A SCENE_B --out FILE.png: draws the loop between
// two stored scenes like Fig. 4 and 5 of the paper (GetScene with thumbnails,
// ListLoops to find the pair). When no loop joins them it still draws both
// scenes, their objects unjoined, says so on stderr and exits 0: the picture
// asked for was written, and "these two are not a stored loop" is an answer.
#include <cstdint>
#include <iostream>
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <optional>

#include "clients/commands.h"
#include "clients/grpc_client.h"
#include "clients/json_writer.h"
#include "clients/loop_drawing.h"
#include "clients/loop_listing.h"
#include "placerec/v1/placerec.grpc.pb.h"

namespace placerec::cli {
namespace {

struct ShowLoopArgs {
  ConnectionFlags connection;
  std::int64_t scene_a = 0;
  std::int64_t scene_b = 0;
  std::string out;
};

grpc::Status FetchScene(placerec::v1::PlaceRecognition::Stub& stub, const Connection& server, std::int64_t id,
                        placerec::v1::GetSceneResponse& scene) {
  grpc::ClientContext context;
  server.PrepareCall(context);
  placerec::v1::GetSceneRequest request;
  request.set_scene_id(id);
  request.set_include_thumbnail(true);
  return stub.GetScene(&context, request, &scene);
}

// The stored loop joining a and b (either one may be the frame that closed it).
grpc::Status FindLoop(placerec::v1::PlaceRecognition::Stub& stub, const Connection& server,
                      const placerec::v1::GetSceneResponse& a, std::int64_t b,
                      std::optional<placerec::v1::LoopEvent>& found) {
  placerec::v1::ListLoopsRequest filter;
  filter.set_robot_id(
      a.robot_id());  // loops where either scene is a's robot's: b's loop with a is among them
  return ForEachLoop(stub, server, filter, [&](const placerec::v1::LoopEvent& event) {
    const std::int64_t closing = event.scene_id(), earlier = event.matched().scene_id();
    if ((closing == a.scene_id() && earlier == b) || (closing == b && earlier == a.scene_id())) {
      found = event;
      return false;
    }
    return true;
  });
}

// The loop's object pairs as (object of a, object of b).
ObjectPairs PairsOf(const placerec::v1::LoopEvent& loop, std::int64_t a) {
  ObjectPairs pairs;
  for (const placerec::v1::ObjectMatch& match : loop.matched().matches()) {
    if (loop.scene_id() == a) {
      pairs.emplace_back(match.query_object(), match.matched_object());
    } else {
      pairs.emplace_back(match.matched_object(), match.query_object());
    }
  }
  return pairs;
}

void PrintResult(const ShowLoopArgs& args, bool json, const std::optional<placerec::v1::LoopEvent>& loop,
                 const cv::Mat& picture) {
  if (json) {
    JsonWriter out;
    out.BeginObject().Key("scene_a").Integer(args.scene_a).Key("scene_b").Integer(args.scene_b);
    out.Key("loop_found").Bool(loop.has_value());
    out.Key("loop_id").Integer(loop ? loop->loop_id() : 0);
    out.Key("object_pairs").Integer(loop ? loop->matched().matches_size() : 0);
    out.Key("out").String(args.out).Key("width").Integer(picture.cols).Key("height").Integer(picture.rows);
    out.EndObject();
    std::cout << out.str() << "\n";
  } else if (loop) {
    std::cout << "loop " << loop->loop_id() << ": " << loop->matched().matches_size()
              << " object pairs drawn to " << args.out << " (" << picture.cols << "x" << picture.rows
              << ")\n";
  }
  if (!loop) {
    std::cerr << "placerec show-loop: no loop is stored between scenes " << args.scene_a << " and "
              << args.scene_b << ": drew their objects unjoined to " << args.out << "\n";
  }
}

int RunShowLoop(const ShowLoopArgs& args) {
  if (!cv::haveImageWriter(args.out)) {
    std::cerr << "placerec show-loop: --out " << args.out
              << ": not an image type OpenCV can write (use .png)\n";
    return kExitUsage;
  }
  Result<Connection> server = Connection::Open(args.connection);
  if (!server.ok()) return ReportOpenFailure(server.status());
  const auto stub = placerec::v1::PlaceRecognition::NewStub(server->channel());
  placerec::v1::GetSceneResponse a, b;
  for (auto [id, scene] : {std::pair{args.scene_a, &a}, std::pair{args.scene_b, &b}}) {
    if (grpc::Status s = FetchScene(*stub, *server, id, *scene); !s.ok()) return ReportRpcFailure(*server, s);
  }
  Result<cv::Mat> thumb_a = DecodeThumbnail(a.thumbnail_jpeg());
  Result<cv::Mat> thumb_b = DecodeThumbnail(b.thumbnail_jpeg());
  for (auto [id, thumb] : {std::pair{args.scene_a, &thumb_a}, std::pair{args.scene_b, &thumb_b}}) {
    if (thumb->ok()) continue;
    std::cerr << "placerec show-loop: scene " << id << ": " << thumb->status().message() << "\n";
    return kExitFailure;
  }
  std::optional<placerec::v1::LoopEvent> loop;
  if (grpc::Status s = FindLoop(*stub, *server, a, args.scene_b, loop); !s.ok()) {
    return ReportRpcFailure(*server, s);
  }
  const cv::Mat picture =
      DrawLoop({*thumb_a, a}, {*thumb_b, b}, loop ? PairsOf(*loop, args.scene_a) : ObjectPairs());
  try {
    if (!cv::imwrite(args.out, picture)) {
      std::cerr << "placerec show-loop: cannot write " << args.out << "\n";
      return kExitFailure;
    }
  } catch (const cv::Exception& e) {
    std::cerr << "placerec show-loop: cannot write " << args.out << ": " << e.what() << "\n";
    return kExitFailure;
  }
  PrintResult(args, server->json(), loop, picture);
  return kExitOk;
}

}  // namespace

void AddShowLoopCommand(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<ShowLoopArgs>();
  CLI::App* command = app.add_subcommand(
      "show-loop",
      "Draw the loop between two stored scenes: thumbnails side by side, matched objects joined");
  command->add_option("SCENE_A", args->scene_a, "a scene id")->required()->check(CLI::PositiveNumber);
  command->add_option("SCENE_B", args->scene_b, "the other scene id")->required()->check(CLI::PositiveNumber);
  command->add_option("--out", args->out, "the picture to write (PNG)")->required();
  args->connection.Register(*command);
  command->callback([args, &exit_code] {
    exit_code = RunCatching("placerec show-loop", [&] { return RunShowLoop(*args); });
  });
}

}  // namespace placerec::cli
