// `placerec-server --role extractor`: the stateless extraction tier
// (server/README.md "Two tiers"). Serves placerec.v1.Extractor with the
// health service, on the same listen address, TLS/mTLS, message and image
// limits and connection limits as the index server; no database.
#pragma once

#include "server/server_options.h"

namespace placerec::server {

// Serves until SIGTERM/SIGINT, then drains (--shutdown-grace); the exit code.
int ServeExtractor(const ServerOptions& options);

}  // namespace placerec::server
