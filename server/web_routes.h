// The web view's routes, each as thin as a gRPC handler: check the role,
// validate, read through the store or the stats the operator RPCs use,
// convert (web_json.h), answer.
//
// | route                           | role check as | answer                                   |
// | GET /, /app.js, /app.css        | none (1)      | the page, compiled in (web_assets.h)     |
// | GET /api/stats                  | GetStats      | StatsJson                                |
// | GET /api/robots                 | GetStats      | RobotsJson                               |
// | GET /api/loops?after&limit&order| ListLoops     | LoopsJson (web_request.h: ParseLoopsQuery)|
// | GET /api/scenes/ID              | GetScene      | SceneJson, with the scene's newest loops |
// | GET /api/scenes/ID/thumbnail.jpg| GetScene      | the stored JPEG                          |
// | anything else                   | none          | 404; methods other than GET/HEAD 405     |
//
// (1) A browser cannot put a bearer token on the navigation that loads a
// page, so the page itself (the same bytes for everyone, no data in it) is
// served without one; it asks for the token and sends it on every JSON and
// picture request, which all need the operator role.
//
// Thread-safe: handlers run on the HTTP server's threads and share only
// the (thread-safe) ServiceContext.
#pragma once

#include "server/service_context.h"

namespace httplib {
class Server;
}

namespace placerec::server {

// Registers the routes, the refusals of unknown ones and the security
// headers; `context` must outlive `http`.
void RegisterWebRoutes(httplib::Server& http, ServiceContext& context);

}  // namespace placerec::server
