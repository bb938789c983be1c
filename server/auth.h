// Bearer tokens and the two roles of the placerec.v1 API: who may call what.
//
//   Result<TokenAuthorizer> authorizer = LoadTokenAuthorizer(options.tokens_file);  // "" = off
//   ...at the top of a handler:
//   if (Status s = authorizer.Authorize(*call, Rpc::kSubmitImage, request->robot_id()); !s.ok()) ...
//
// The token file holds one `TOKEN NAME ROLE` a line (blank lines and lines
// whose first field starts with `#` are skipped):
//
//   # robots: NAME is the robot id the token may submit frames for
//   4f9c0e2a7d1b83c5e6a09f7d alpha robot
//   # operators: NAME is who holds the token (for the logs)
//   b7e1d04c9a2f65e8c3d1f0a9 night-shift operator
//
// A client sends `authorization: Bearer TOKEN` metadata on every call.
//
// | role     | SubmitImage, StreamFrames | QueryPlace | ListLoops, WatchLoops, GetScene, GetStats |
// | robot    | its own robot id only     | yes        | no                                        |
// | operator | no                        | yes        | yes                                       |
//
// Why a check inside each handler rather than a grpc::AuthMetadataProcessor
// (measured on Debian's gRPC 1.51.1): SetAuthMetadataProcessor on
// InsecureServerCredentials aborts the process (GPR_ASSERT), so --insecure
// would need a second path; Process() is handed the connection's AuthContext,
// shared by every call on it, so an identity added per call piles up (the
// third call on one channel saw three names) and names no single call; and a
// processor gates every service on the port, the health service included.
// One per-call check works the same over TLS, mTLS and plaintext.
//
// Tokens are secrets: no message or log line of this module contains one
// (parse errors name the line instead).
//
// Thread-safe: a TokenAuthorizer is immutable after construction.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <grpcpp/server_context.h>
#include <grpcpp/support/string_ref.h>

#include "core/status.h"

namespace placerec::server {

enum class Role { kRobot, kOperator };

// The RPCs of placerec.v1.PlaceRecognition, for the role table.
enum class Rpc { kSubmitImage, kStreamFrames, kQueryPlace, kListLoops, kWatchLoops, kGetScene, kGetStats, kForgetScenes };

// "SubmitImage", ... as in the proto.
const char* RpcName(Rpc rpc);

// The RPC a gRPC method path names ("/placerec.v1.PlaceRecognition/SubmitImage"),
// or nullopt for any other path.
std::optional<Rpc> RpcOfPath(std::string_view path);

// One line of the token file.
struct TokenGrant {
  std::string token;  // the secret: at least kMinTokenLength printable ASCII characters
  std::string name;   // the robot id (role robot) or the operator's name, 1-64 of [A-Za-z0-9._-]
  Role role = Role::kRobot;
};

// Shorter tokens are refused: 16 characters are 96 bits or more when drawn
// at random from base64, too many to guess over the network.
inline constexpr std::size_t kMinTokenLength = 16;

// Parses token file text. InvalidArgument naming the line ("line 3: ...") for
// a wrong field count, a token shorter than kMinTokenLength or holding a
// character that gRPC metadata cannot carry, a duplicate token, an unknown
// role or a bad name. Several tokens may share a name (rotating a robot's
// token). Takes untrusted text and never crashes on it.
Result<std::vector<TokenGrant>> ParseTokenFile(std::string_view text);

// A call's metadata, as grpc::ServerContextBase::client_metadata() gives it.
using CallMetadata = std::multimap<grpc::string_ref, grpc::string_ref>;

class TokenAuthorizer {
 public:
  // Authorization off: every call is allowed (the server runs without --tokens).
  TokenAuthorizer() = default;
  // Authorization on, for these grants (tokens distinct, as ParseTokenFile
  // returns them).
  explicit TokenAuthorizer(std::vector<TokenGrant> grants);

  bool enabled() const { return enabled_; }

  // The check at the top of every handler, before validation. robot_id is the
  // robot the call submits frames for (SubmitImage's request, each frame of
  // StreamFrames); empty when the call names none (QueryPlace, the operator
  // RPCs, the start of a stream, or a request whose robot id is missing,
  // which validation then refuses).
  // UNAUTHENTICATED: no `authorization: Bearer TOKEN`, or an unknown token.
  // PERMISSION_DENIED: the token's role may not call `rpc`, or a robot token
  // names another robot.
  Status Authorize(const grpc::ServerContextBase& call, Rpc rpc, std::string_view robot_id = {}) const;

  // The same decision on metadata given directly (what Authorize reads from
  // the call).
  Status AuthorizeMetadata(const CallMetadata& metadata, Rpc rpc, std::string_view robot_id = {}) const;

  // A known token of either role (UNAUTHENTICATED otherwise): for a call
  // that is in no row of the role table.
  Status AuthenticateMetadata(const CallMetadata& metadata) const;

 private:
  // The grant holding `token`, or null. Every grant is compared, each in time
  // that does not depend on where the tokens differ.
  const TokenGrant* Find(std::string_view token) const;

  bool enabled_ = false;
  std::vector<TokenGrant> grants_;
};

// Empty path: authorization off. Otherwise the file is read and parsed:
// NotFound when it cannot be read, InvalidArgument ("tokens file F: line N:
// ...") when it does not parse or holds no token. Warns when other users may
// read it.
Result<TokenAuthorizer> LoadTokenAuthorizer(const std::string& tokens_file);

}  // namespace placerec::server
