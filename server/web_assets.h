// The web view's page, compiled into the binary (server/web/ holds the
// sources; server/web/embed_assets.cmake turns them into a table at build
// time): nothing to install, nothing fetched from elsewhere.
//
//   const WebAsset* asset = FindWebAsset("/app.js");   // null for any other path
//
// Thread-safe (immutable data).
#pragma once

#include <string_view>

namespace placerec::server {

struct WebAsset {
  std::string_view path;          // "/", "/app.js", "/app.css"
  std::string_view content_type;  // with its charset
  std::string_view body;
};

// The asset served at exactly this path, or null.
const WebAsset* FindWebAsset(std::string_view path);

}  // namespace placerec::server
