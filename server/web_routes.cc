#include "server/web_routes.h"

#include <httplib.h>
#include <spdlog/spdlog.h>

#include <functional>
#include <optional>

#include "server/server_stats.h"
#include "server/web_assets.h"
#include "server/web_json.h"
#include "server/web_request.h"

namespace placerec::server {
namespace {

constexpr char kJson[] = "application/json";
constexpr std::size_t kMaxLoggedPath = 100;

struct Reply {
  std::string content_type;
  std::string body;
};
using Handler = std::function<Result<Reply>(ServiceContext&, const httplib::Request&)>;

Reply Json(std::string body) { return {kJson, std::move(body)}; }

// The request's Authorization headers as the gRPC metadata the authorizer
// reads, so that both ports make one decision. Views into `request`.
CallMetadata MetadataOf(const httplib::Request& request) {
  CallMetadata metadata;
  const auto [first, last] = request.headers.equal_range("Authorization");
  for (auto it = first; it != last; ++it) metadata.emplace("authorization", grpc::string_ref(it->second));
  return metadata;
}

Status Authorize(const TokenAuthorizer& authorizer, const httplib::Request& request, Rpc rpc) {
  return authorizer.AuthorizeMetadata(MetadataOf(request), rpc);
}

// A path is the client's text: bounded and printable before it is logged.
std::string LoggablePath(const std::string& path) {
  std::string out = path.substr(0, kMaxLoggedPath);
  for (char& c : out) {
    if (c < 0x20 || c > 0x7E) c = '?';
  }
  return out;
}

void Refuse(const char* route, const httplib::Request& request, const Status& status, httplib::Response& response) {
  spdlog::warn("web {} {} from {} refused: {}", route, LoggablePath(request.path), request.remote_addr,
               status.ToString());
  response.status = HttpStatusOf(status.code());
  if (status.code() == StatusCode::kUnauthenticated) response.set_header("WWW-Authenticate", "Bearer realm=\"placerec\"");
  response.set_content(ErrorJson(status), kJson);
}

// A route: the role check (when `rpc` is set), the handler, the refusal and
// the metrics, the same for every route.
httplib::Server::Handler Guard(ServiceContext& context, const char* route, std::optional<Rpc> rpc, Handler handler) {
  return [&context, route, rpc, handler = std::move(handler)](const httplib::Request& request,
                                                              httplib::Response& response) {
    const Clock::time_point start = Clock::now();
    Status status = rpc ? Authorize(context.authorizer, request, *rpc) : Status::Ok();
    if (status.ok()) {
      Result<Reply> reply = handler(context, request);
      status = reply.status();
      if (reply.ok()) response.set_content(std::move(reply->body), reply->content_type);
    }
    if (!status.ok()) Refuse(route, request, status, response);
    context.metrics.RecordRequest(route, static_cast<grpc::StatusCode>(status.code()),
                                  std::chrono::duration<double>(Clock::now() - start).count());
  };
}

// nginx's auth_request in front of the gRPC port (docker/nginx/front.conf.template):
// may the call on X-Original-URI go on? Decided on its path and its
// Authorization header before nginx passes on any of its body: 200, or 401
// / 403 with the reason, which nginx answers the client with (gRPC's
// UNAUTHENTICATED and PERMISSION_DENIED). The role table of auth.h for
// placerec.v1's calls, a known token for any other path, none for the
// health service (as on the gRPC port). A robot call's robot id is in its
// body: the handler still checks it.
Result<Reply> AuthorizeGrpcCall(ServiceContext& context, const httplib::Request& request) {
  const std::string path = request.get_header_value("X-Original-URI");
  if (path.rfind("/grpc.health.v1.Health/", 0) == 0) return Reply{"text/plain", ""};
  const CallMetadata metadata = MetadataOf(request);
  const std::optional<Rpc> rpc = RpcOfPath(path);
  const Status status = rpc ? context.authorizer.AuthorizeMetadata(metadata, *rpc)
                            : context.authorizer.AuthenticateMetadata(metadata);
  if (!status.ok()) return status;
  return Reply{"text/plain", ""};
}

Result<Reply> Stats(ServiceContext& context, const httplib::Request& request) {
  if (Status s = ExpectNoQuery(request.params); !s.ok()) return s;
  const Result<ServerStats> stats = ReadServerStats(context);
  if (!stats.ok()) return stats.status();
  return Json(StatsJson(*stats));
}

Result<Reply> Robots(ServiceContext& context, const httplib::Request& request) {
  if (Status s = ExpectNoQuery(request.params); !s.ok()) return s;
  const Result<std::vector<RobotSummary>> robots = context.store.ListRobots(kMaxWebRobots);
  if (!robots.ok()) return robots.status();
  return Json(RobotsJson(*robots));
}

Result<Reply> Loops(ServiceContext& context, const httplib::Request& request) {
  const Result<LoopFilter> filter = ParseLoopsQuery(request.params);
  if (!filter.ok()) return filter.status();
  const Result<std::vector<LoopRecord>> loops = context.store.ListLoops(*filter);
  if (!loops.ok()) return loops.status();
  return Json(LoopsJson(*loops));
}

// The scene named by the route's first capture.
Result<SceneDetails> RequestedScene(ServiceContext& context, const httplib::Request& request) {
  const Result<SceneId> id = ParseSceneId(request.matches[1].str());
  if (!id.ok()) return id.status();
  if (Status s = ExpectNoQuery(request.params); !s.ok()) return s;
  return context.store.GetScene(*id);
}

Result<Reply> Scene(ServiceContext& context, const httplib::Request& request) {
  const Result<SceneDetails> scene = RequestedScene(context, request);
  if (!scene.ok()) return scene.status();
  LoopFilter filter;
  filter.scene = scene->summary.id;
  filter.limit = kSceneLoops;
  filter.newest_first = true;
  const Result<std::vector<LoopRecord>> loops = context.store.ListLoops(filter);
  if (!loops.ok()) return loops.status();
  return Json(SceneJson(*scene, *loops));
}

Result<Reply> Thumbnail(ServiceContext& context, const httplib::Request& request) {
  const Result<SceneDetails> scene = RequestedScene(context, request);
  if (!scene.ok()) return scene.status();
  if (scene->thumbnail_jpeg.empty()) {
    return NotFoundError("scene " + std::to_string(scene->summary.id.value) + " has no thumbnail");
  }
  return Reply{"image/jpeg", std::string(scene->thumbnail_jpeg.begin(), scene->thumbnail_jpeg.end())};
}

// The page's files, and 404 for every other path.
Result<Reply> Page(ServiceContext& /*context*/, const httplib::Request& request) {
  const WebAsset* asset = FindWebAsset(request.path);
  if (asset == nullptr) return NotFoundError("no such page");
  if (Status s = ExpectNoQuery(request.params); !s.ok()) return s;
  return Reply{std::string(asset->content_type), std::string(asset->body)};
}

// Sent with every answer: nothing but this server may run or be loaded in
// the page, no answer is cached or framed, and no type is sniffed.
httplib::Headers SecurityHeaders() {
  return {{"Content-Security-Policy",
           "default-src 'none'; script-src 'self'; style-src 'self'; img-src 'self' blob: data:; connect-src 'self'; "
           "base-uri 'none'; form-action 'none'; frame-ancestors 'none'"},
          {"X-Content-Type-Options", "nosniff"},
          {"X-Frame-Options", "DENY"},
          {"Referrer-Policy", "no-referrer"},
          {"Cache-Control", "no-store"}};
}

// Refuses a query string longer than any the page sends, before routing.
httplib::Server::HandlerResponse CheckTarget(const httplib::Request& request, httplib::Response& response) {
  const std::size_t question = request.target.find('?');
  if (question == std::string::npos || request.target.size() - question - 1 <= kMaxQueryBytes) {
    return httplib::Server::HandlerResponse::Unhandled;
  }
  Refuse("WebRequest", request, InvalidArgumentError("query string longer than " + std::to_string(kMaxQueryBytes) +
                                                         " bytes"),
         response);
  return httplib::Server::HandlerResponse::Handled;
}

// What the HTTP library refused by itself, in words.
const char* LibraryRefusal(int http_status) {
  switch (http_status) {
    case 400: return "malformed HTTP request";
    case 404: return "no such page";
    case 413: return "request body too large";
    case 414: return "request URI too long";
    default: return "request refused";
  }
}

// The errors the HTTP library answers itself (a malformed request line, a
// too long URI or body) get the same JSON body as ours.
httplib::Server::HandlerResponse FillError(const httplib::Request& /*request*/, httplib::Response& response) {
  if (!response.body.empty()) return httplib::Server::HandlerResponse::Unhandled;
  const StatusCode code = response.status == 404 ? StatusCode::kNotFound : StatusCode::kInvalidArgument;
  response.set_content(ErrorJson(Status(code, LibraryRefusal(response.status))), kJson);
  return httplib::Server::HandlerResponse::Handled;
}

void MethodNotAllowed(const httplib::Request& request, httplib::Response& response) {
  spdlog::warn("web {} {} from {} refused: method not allowed", LoggablePath(request.method),
               LoggablePath(request.path), request.remote_addr);
  response.status = 405;
  response.set_header("Allow", "GET, HEAD");
  response.set_content(ErrorJson(InvalidArgumentError("the web view is read-only: GET and HEAD only")), kJson);
}

}  // namespace

void RegisterWebRoutes(httplib::Server& http, ServiceContext& context) {
  http.set_default_headers(SecurityHeaders());
  http.set_pre_routing_handler(CheckTarget);
  http.set_error_handler(httplib::Server::HandlerWithResponse(FillError));
  http.Get("/api/stats", Guard(context, "WebStats", Rpc::kGetStats, Stats));
  http.Get("/api/robots", Guard(context, "WebRobots", Rpc::kGetStats, Robots));
  http.Get("/api/loops", Guard(context, "WebLoops", Rpc::kListLoops, Loops));
  http.Get(R"(/api/scenes/([^/]*))", Guard(context, "WebScene", Rpc::kGetScene, Scene));
  http.Get(R"(/api/scenes/([^/]*)/thumbnail\.jpg)", Guard(context, "WebThumbnail", Rpc::kGetScene, Thumbnail));
  http.Get("/auth/grpc", Guard(context, "WebAuthGrpc", std::nullopt, AuthorizeGrpcCall));
  http.Get(".*", Guard(context, "WebPage", std::nullopt, Page));
  http.Post(".*", MethodNotAllowed);
  http.Put(".*", MethodNotAllowed);
  http.Patch(".*", MethodNotAllowed);
  http.Delete(".*", MethodNotAllowed);
  http.Options(".*", MethodNotAllowed);
}

}  // namespace placerec::server
