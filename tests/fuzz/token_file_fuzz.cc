// The token file parser (server/auth.h) on any text: no crash, no error
// message that holds a field long enough to be a token, and every parsed
// token authorizes its own holder.
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "server/auth.h"
#include "tests/fuzz/fuzz_check.h"

namespace {

using placerec::fuzz::Check;
using placerec::server::Rpc;

bool IsBlank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f' || c == '\n'; }

// Whether any whitespace-separated field of `text` that could be a token
// appears in `message`.
bool EchoesALongField(std::string_view text, const std::string& message) {
  std::size_t i = 0;
  while (i < text.size()) {
    while (i < text.size() && IsBlank(text[i])) ++i;
    const std::size_t start = i;
    while (i < text.size() && !IsBlank(text[i])) ++i;
    const std::string_view field = text.substr(start, i - start);
    if (field.size() >= placerec::server::kMinTokenLength && message.find(field) != std::string::npos) return true;
  }
  return false;
}

void CheckGrantsAuthorizeTheirHolders(const std::vector<placerec::server::TokenGrant>& grants) {
  const placerec::server::TokenAuthorizer authorizer(grants);
  for (const placerec::server::TokenGrant& grant : grants) {
    const std::string authorization = "Bearer " + grant.token;
    const std::string key = "authorization";
    placerec::server::CallMetadata metadata;
    metadata.emplace(grpc::string_ref(key), grpc::string_ref(authorization));
    const bool robot = grant.role == placerec::server::Role::kRobot;
    const Rpc own = robot ? Rpc::kSubmitImage : Rpc::kGetStats;
    Check(authorizer.AuthorizeMetadata(metadata, own, robot ? grant.name : std::string()).ok(),
          "a parsed token authorizes its own role");
    Check(authorizer.AuthorizeMetadata(metadata, robot ? Rpc::kGetStats : Rpc::kSubmitImage).code() ==
              placerec::StatusCode::kPermissionDenied,
          "a parsed token is denied the other role's RPCs");
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const placerec::Result<std::vector<placerec::server::TokenGrant>> grants = placerec::server::ParseTokenFile(text);
  if (!grants.ok()) {
    Check(!EchoesALongField(text, grants.status().message()), "a token file error never holds a token");
    return 0;
  }
  for (const placerec::server::TokenGrant& grant : *grants) {
    Check(grant.token.size() >= placerec::server::kMinTokenLength, "parsed tokens are long enough");
  }
  CheckGrantsAuthorizeTheirHolders(*grants);
  return 0;
}
