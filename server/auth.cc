#include "server/auth.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <unordered_map>

#include "server/validation.h"

namespace placerec::server {
namespace {

constexpr std::string_view kAuthorizationKey = "authorization";
constexpr std::string_view kBearerScheme = "bearer ";

bool IsBlank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

std::vector<std::string_view> SplitFields(std::string_view line) {
  std::vector<std::string_view> fields;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && IsBlank(line[i])) ++i;
    const std::size_t start = i;
    while (i < line.size() && !IsBlank(line[i])) ++i;
    if (i > start) fields.push_back(line.substr(start, i - start));
  }
  return fields;
}

Status LineError(int line_number, const std::string& what) {
  return InvalidArgumentError("line " + std::to_string(line_number) + ": " + what);
}

// gRPC metadata values travel as HTTP/2 header values: printable ASCII.
bool IsMetadataSafe(std::string_view token) {
  return std::all_of(token.begin(), token.end(), [](char c) { return c > 0x20 && c < 0x7F; });
}

Status CheckToken(std::string_view token) {
  if (token.size() < kMinTokenLength) {
    return InvalidArgumentError("token is shorter than " + std::to_string(kMinTokenLength) + " characters");
  }
  if (!IsMetadataSafe(token)) return InvalidArgumentError("token holds a character other than printable ASCII");
  return Status::Ok();
}

// The role field is not echoed: a line with its fields swapped would put the
// token there.
Result<Role> ParseRole(std::string_view field) {
  if (field == "robot") return Role::kRobot;
  if (field == "operator") return Role::kOperator;
  return InvalidArgumentError("unknown role (expected robot or operator)");
}

// Robot ids and operator names share one alphabet, so every name is safe to log.
Status CheckName(std::string_view name, Role role) {
  const Status valid = ValidateRobotId(name);
  if (valid.ok()) return valid;
  if (role == Role::kRobot) return InvalidArgumentError("robot id: " + valid.message());
  return InvalidArgumentError("operator name must be 1-64 characters of A-Z a-z 0-9 . _ -");
}

// One data line: its grant, or what is wrong with it.
Result<TokenGrant> ParseGrant(const std::vector<std::string_view>& fields) {
  if (fields.size() != 3) {
    return InvalidArgumentError("expected TOKEN NAME ROLE, found " + std::to_string(fields.size()) + " fields");
  }
  if (Status s = CheckToken(fields[0]); !s.ok()) return s;
  const Result<Role> role = ParseRole(fields[2]);
  if (!role.ok()) return role.status();
  if (Status s = CheckName(fields[1], *role); !s.ok()) return s;
  return TokenGrant{std::string(fields[0]), std::string(fields[1]), *role};
}

// As Go's subtle.ConstantTimeCompare: the lengths are not secret, the bytes
// are, so every byte is looked at whatever the first difference.
bool ConstantTimeEquals(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  unsigned char difference = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    difference |= static_cast<unsigned char>(a[i] ^ b[i]);
  }
  return difference == 0;
}

bool EqualsIgnoringCase(std::string_view a, std::string_view b) {
  return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](char x, char y) {
           return std::tolower(static_cast<unsigned char>(x)) == std::tolower(static_cast<unsigned char>(y));
         });
}

Status Unauthenticated(std::string message) { return Status(StatusCode::kUnauthenticated, std::move(message)); }
Status PermissionDenied(std::string message) { return Status(StatusCode::kPermissionDenied, std::move(message)); }

// The token of the call's only `authorization: Bearer TOKEN` entry.
Result<std::string_view> BearerToken(const CallMetadata& metadata) {
  const auto [first, last] = metadata.equal_range(grpc::string_ref(kAuthorizationKey.data(), kAuthorizationKey.size()));
  if (first == last) return Unauthenticated("no token: send 'authorization: Bearer TOKEN' metadata");
  if (std::next(first) != last) return Unauthenticated("more than one authorization metadata entry");
  const std::string_view value(first->second.data(), first->second.size());
  // RFC 7235: the scheme name is case-insensitive.
  const bool bearer =
      value.size() > kBearerScheme.size() && EqualsIgnoringCase(value.substr(0, kBearerScheme.size()), kBearerScheme);
  if (!bearer) return Unauthenticated("authorization metadata is not 'Bearer TOKEN'");
  return value.substr(kBearerScheme.size());
}

bool RoleMayCall(Role role, Rpc rpc) {
  switch (rpc) {
    case Rpc::kSubmitImage:
    case Rpc::kStreamFrames:
      return role == Role::kRobot;
    case Rpc::kQueryPlace:
      return true;
    case Rpc::kListLoops:
    case Rpc::kWatchLoops:
    case Rpc::kGetScene:
    case Rpc::kGetStats:
    case Rpc::kForgetScenes:
      return role == Role::kOperator;
  }
  return false;
}

std::string Describe(const TokenGrant& grant) {
  return (grant.role == Role::kRobot ? "the token of robot " : "the token of operator ") + grant.name;
}

// A robot token submits frames for its own robot id only. The request's id
// is echoed only when it is a valid one: this check runs before validation.
Status CheckRobot(const TokenGrant& grant, Rpc rpc, std::string_view robot_id) {
  const bool submits = rpc == Rpc::kSubmitImage || rpc == Rpc::kStreamFrames;
  if (grant.role != Role::kRobot || !submits || robot_id.empty() || robot_id == grant.name) return Status::Ok();
  const std::string other = ValidateRobotId(robot_id).ok() ? "robot " + std::string(robot_id) : "another robot";
  return PermissionDenied("token of robot " + grant.name + " cannot submit frames of " + other);
}

Result<std::string> ReadWholeFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return NotFoundError("cannot read " + path);
  std::stringstream contents;
  contents << in.rdbuf();
  return contents.str();
}

void WarnIfOthersMayRead(const std::string& path) {
  namespace fs = std::filesystem;
  std::error_code error;
  const fs::perms perms = fs::status(path, error).permissions();
  if (error) return;
  if ((perms & (fs::perms::group_read | fs::perms::others_read)) != fs::perms::none) {
    spdlog::warn("tokens file {} is readable by other users (chmod 600 it)", path);
  }
}

}  // namespace

const char* RpcName(Rpc rpc) {
  switch (rpc) {
    case Rpc::kSubmitImage: return "SubmitImage";
    case Rpc::kStreamFrames: return "StreamFrames";
    case Rpc::kQueryPlace: return "QueryPlace";
    case Rpc::kListLoops: return "ListLoops";
    case Rpc::kWatchLoops: return "WatchLoops";
    case Rpc::kGetScene: return "GetScene";
    case Rpc::kGetStats: return "GetStats";
    case Rpc::kForgetScenes: return "ForgetScenes";
  }
  return "unknown RPC";
}

std::optional<Rpc> RpcOfPath(std::string_view path) {
  constexpr std::string_view kService = "/placerec.v1.PlaceRecognition/";
  if (path.substr(0, kService.size()) != kService) return std::nullopt;
  const std::string_view method = path.substr(kService.size());
  for (const Rpc rpc : {Rpc::kSubmitImage, Rpc::kStreamFrames, Rpc::kQueryPlace, Rpc::kListLoops, Rpc::kWatchLoops,
                        Rpc::kGetScene, Rpc::kGetStats, Rpc::kForgetScenes}) {
    if (method == RpcName(rpc)) return rpc;
  }
  return std::nullopt;
}

Result<std::vector<TokenGrant>> ParseTokenFile(std::string_view text) {
  std::vector<TokenGrant> grants;
  std::unordered_map<std::string_view, int> line_of_token;  // views into `text`
  int line_number = 0;
  while (!text.empty()) {
    const std::size_t end = text.find('\n');
    const std::string_view line = text.substr(0, end);
    text = end == std::string_view::npos ? std::string_view() : text.substr(end + 1);
    ++line_number;
    const std::vector<std::string_view> fields = SplitFields(line);
    if (fields.empty() || fields.front().front() == '#') continue;
    Result<TokenGrant> grant = ParseGrant(fields);
    if (!grant.ok()) return LineError(line_number, grant.status().message());
    const auto [first, inserted] = line_of_token.emplace(fields[0], line_number);
    if (!inserted) {
      return LineError(line_number, "duplicate token (first on line " + std::to_string(first->second) + ")");
    }
    grants.push_back(std::move(*grant));
  }
  return grants;
}

TokenAuthorizer::TokenAuthorizer(std::vector<TokenGrant> grants) : enabled_(true), grants_(std::move(grants)) {}

const TokenGrant* TokenAuthorizer::Find(std::string_view token) const {
  const TokenGrant* found = nullptr;
  for (const TokenGrant& grant : grants_) {
    if (ConstantTimeEquals(grant.token, token)) found = &grant;
  }
  return found;
}

Status TokenAuthorizer::Authorize(const grpc::ServerContextBase& call, Rpc rpc, std::string_view robot_id) const {
  return AuthorizeMetadata(call.client_metadata(), rpc, robot_id);
}

Status TokenAuthorizer::AuthorizeMetadata(const CallMetadata& metadata, Rpc rpc, std::string_view robot_id) const {
  if (!enabled_) return Status::Ok();
  const Result<std::string_view> token = BearerToken(metadata);
  if (!token.ok()) return token.status();
  const TokenGrant* grant = Find(*token);
  if (grant == nullptr) return Unauthenticated("unknown token");
  if (!RoleMayCall(grant->role, rpc)) {
    return PermissionDenied(Describe(*grant) + " may not call " + RpcName(rpc));
  }
  return CheckRobot(*grant, rpc, robot_id);
}

Status TokenAuthorizer::AuthenticateMetadata(const CallMetadata& metadata) const {
  if (!enabled_) return Status::Ok();
  const Result<std::string_view> token = BearerToken(metadata);
  if (!token.ok()) return token.status();
  return Find(*token) == nullptr ? Unauthenticated("unknown token") : Status::Ok();
}

Result<TokenAuthorizer> LoadTokenAuthorizer(const std::string& tokens_file) {
  if (tokens_file.empty()) return TokenAuthorizer();
  const Result<std::string> text = ReadWholeFile(tokens_file);
  if (!text.ok()) return text.status();
  Result<std::vector<TokenGrant>> grants = ParseTokenFile(*text);
  if (!grants.ok()) return InvalidArgumentError("tokens file " + tokens_file + ": " + grants.status().message());
  if (grants->empty()) return InvalidArgumentError("tokens file " + tokens_file + " holds no token");
  WarnIfOthersMayRead(tokens_file);
  return TokenAuthorizer(std::move(*grants));
}

}  // namespace placerec::server
