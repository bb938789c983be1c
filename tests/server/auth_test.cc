// The token file parser and the per-call authorization of server/auth.h,
// without a server: metadata is given directly.
#include "server/auth.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <random>

namespace placerec::server {
namespace {

constexpr char kAlphaToken[] = "alpha-token-0123456789";
constexpr char kBravoToken[] = "bravo-token-0123456789";
constexpr char kOperatorToken[] = "operator-token-0123456789";

constexpr char kTokenFile[] =
    "# robots\n"
    "alpha-token-0123456789 alpha robot\n"
    "\n"
    "bravo-token-0123456789\tbravo\trobot\r\n"
    "   # operators\n"
    "operator-token-0123456789 night-shift operator\n";

constexpr Rpc kAllRpcs[] = {Rpc::kSubmitImage, Rpc::kStreamFrames, Rpc::kQueryPlace, Rpc::kListLoops,
                            Rpc::kWatchLoops,  Rpc::kGetScene,     Rpc::kGetStats,   Rpc::kForgetScenes};

TokenAuthorizer FleetAuthorizer() {
  Result<std::vector<TokenGrant>> grants = ParseTokenFile(kTokenFile);
  EXPECT_TRUE(grants.ok()) << grants.status().ToString();
  return TokenAuthorizer(std::move(*grants));
}

// Metadata whose views point into `storage`, which must outlive it.
CallMetadata MetadataOf(const std::vector<std::pair<std::string, std::string>>& storage) {
  CallMetadata metadata;
  for (const auto& [key, value] : storage) metadata.emplace(grpc::string_ref(key), grpc::string_ref(value));
  return metadata;
}

Status AuthorizeWith(const TokenAuthorizer& authorizer, const std::string& authorization, Rpc rpc,
                     std::string_view robot_id = {}) {
  const std::vector<std::pair<std::string, std::string>> storage = {{"authorization", authorization},
                                                                     {"user-agent", "auth_test"}};
  return authorizer.AuthorizeMetadata(MetadataOf(storage), rpc, robot_id);
}

Status ParseError(const std::string& text) {
  const Result<std::vector<TokenGrant>> grants = ParseTokenFile(text);
  EXPECT_FALSE(grants.ok()) << "accepted: " << text;
  return grants.ok() ? Status::Ok() : grants.status();
}

// --- the token file -----------------------------------------------------------

TEST(ParseTokenFileTest, ReadsRobotsAndOperatorsSkippingCommentsAndBlankLines) {
  const Result<std::vector<TokenGrant>> grants = ParseTokenFile(kTokenFile);
  ASSERT_TRUE(grants.ok()) << grants.status().ToString();
  ASSERT_EQ(grants->size(), 3u);
  EXPECT_EQ((*grants)[0].token, kAlphaToken);
  EXPECT_EQ((*grants)[0].name, "alpha");
  EXPECT_EQ((*grants)[0].role, Role::kRobot);
  EXPECT_EQ((*grants)[1].token, kBravoToken);  // tabs and CRLF
  EXPECT_EQ((*grants)[1].name, "bravo");
  EXPECT_EQ((*grants)[2].name, "night-shift");
  EXPECT_EQ((*grants)[2].role, Role::kOperator);
}

TEST(ParseTokenFileTest, EmptyTextHoldsNoGrant) {
  const Result<std::vector<TokenGrant>> grants = ParseTokenFile("# nothing yet\n\n");
  ASSERT_TRUE(grants.ok());
  EXPECT_TRUE(grants->empty());
}

TEST(ParseTokenFileTest, SeveralTokensMayShareAName) {
  const Result<std::vector<TokenGrant>> grants =
      ParseTokenFile("old-token-0123456789 alpha robot\nnew-token-0123456789 alpha robot\n");
  ASSERT_TRUE(grants.ok()) << grants.status().ToString();
  EXPECT_EQ(grants->size(), 2u);
}

TEST(ParseTokenFileTest, RefusesAWrongFieldCountNamingTheLine) {
  const Status s = ParseError("# header\nalpha-token-0123456789 alpha\n");
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(s.message(), "line 2: expected TOKEN NAME ROLE, found 2 fields");
  EXPECT_EQ(ParseError("alpha-token-0123456789 alpha robot extra\n").message(),
            "line 1: expected TOKEN NAME ROLE, found 4 fields");
}

TEST(ParseTokenFileTest, RefusesAShortTokenWithoutPrintingIt) {
  const Status s = ParseError("alpha-token-0123456789 alpha robot\n\n\nshort-secret bravo robot\n");
  EXPECT_EQ(s.message(), "line 4: token is shorter than 16 characters");
  EXPECT_EQ(s.message().find("short-secret"), std::string::npos);
}

TEST(ParseTokenFileTest, RefusesATokenGrpcMetadataCannotCarry) {
  const Status s = ParseError("caf\xc3\xa9-token-0123456789 alpha robot\n");
  EXPECT_EQ(s.message(), "line 1: token holds a character other than printable ASCII");
}

TEST(ParseTokenFileTest, RefusesADuplicateTokenNamingBothLines) {
  const Status s = ParseError("alpha-token-0123456789 alpha robot\n# again\nalpha-token-0123456789 bravo robot\n");
  EXPECT_EQ(s.message(), "line 3: duplicate token (first on line 1)");
  EXPECT_EQ(s.message().find(kAlphaToken), std::string::npos);
}

TEST(ParseTokenFileTest, RefusesAnUnknownRoleWithoutEchoingTheField) {
  // Fields in the wrong order can put a token where the role belongs.
  const Status swapped = ParseError("alpha-token-0123456789 alpha bravo-token-0123456789\n");
  EXPECT_EQ(swapped.message(), "line 1: unknown role (expected robot or operator)");
  EXPECT_EQ(swapped.message().find(kBravoToken), std::string::npos);
  EXPECT_EQ(ParseError("alpha-token-0123456789 alpha admin\n").message(),
            "line 1: unknown role (expected robot or operator)");
}

TEST(ParseTokenFileTest, RefusesABadRobotIdOrOperatorName) {
  EXPECT_EQ(ParseError("alpha-token-0123456789 alpha/1 robot\n").message(),
            "line 1: robot id: robot_id may hold only A-Z a-z 0-9 . _ -");
  EXPECT_EQ(ParseError("alpha-token-0123456789 " + std::string(65, 'a') + " robot\n").message(),
            "line 1: robot id: robot_id is longer than 64 characters");
  EXPECT_EQ(ParseError("operator-token-0123456789 ops@night operator\n").message(),
            "line 1: operator name must be 1-64 characters of A-Z a-z 0-9 . _ -");
}

TEST(ParseTokenFileTest, SurvivesBinaryGarbage) {
  std::mt19937 random(7);
  for (int trial = 0; trial < 200; ++trial) {
    std::string text(static_cast<std::size_t>(random() % 300), '\0');
    for (char& c : text) c = static_cast<char>(random());
    const Result<std::vector<TokenGrant>> grants = ParseTokenFile(text);
    if (grants.ok()) {
      for (const TokenGrant& grant : *grants) EXPECT_GE(grant.token.size(), kMinTokenLength);
    }
  }
}

// --- authorization --------------------------------------------------------------

TEST(TokenAuthorizerTest, OffAllowsEveryCallWithoutAToken) {
  const TokenAuthorizer off;
  EXPECT_FALSE(off.enabled());
  for (const Rpc rpc : kAllRpcs) EXPECT_TRUE(off.AuthorizeMetadata(CallMetadata(), rpc, "anyone").ok());
}

TEST(TokenAuthorizerTest, NoTokenIsUnauthenticated) {
  const TokenAuthorizer authorizer = FleetAuthorizer();
  EXPECT_TRUE(authorizer.enabled());
  const Status s = authorizer.AuthorizeMetadata(CallMetadata(), Rpc::kGetStats);
  EXPECT_EQ(s.code(), StatusCode::kUnauthenticated);
  EXPECT_EQ(s.message(), "no token: send 'authorization: Bearer TOKEN' metadata");
}

TEST(TokenAuthorizerTest, AnUnknownOrMalformedTokenIsUnauthenticated) {
  const TokenAuthorizer authorizer = FleetAuthorizer();
  const std::string alpha = kAlphaToken;
  const std::vector<std::string> refused = {"Bearer not-a-known-token-at-all",
                                            "Bearer " + alpha.substr(0, alpha.size() - 1),  // a prefix
                                            "Bearer " + alpha + "x",
                                            "Bearer " + alpha + " ",
                                            "Basic " + alpha,
                                            alpha,
                                            "Bearer ",
                                            ""};
  for (const std::string& authorization : refused) {
    const Status s = AuthorizeWith(authorizer, authorization, Rpc::kQueryPlace);
    EXPECT_EQ(s.code(), StatusCode::kUnauthenticated) << "'" << authorization << "'";
    EXPECT_EQ(s.message().find(kAlphaToken), std::string::npos);
  }
}

TEST(TokenAuthorizerTest, TheSchemeIsCaseInsensitive) {
  const TokenAuthorizer authorizer = FleetAuthorizer();
  EXPECT_TRUE(AuthorizeWith(authorizer, std::string("bearer ") + kAlphaToken, Rpc::kQueryPlace).ok());
  EXPECT_TRUE(AuthorizeWith(authorizer, std::string("BEARER ") + kAlphaToken, Rpc::kQueryPlace).ok());
}

TEST(TokenAuthorizerTest, TwoAuthorizationEntriesAreUnauthenticated) {
  const TokenAuthorizer authorizer = FleetAuthorizer();
  const std::vector<std::pair<std::string, std::string>> storage = {
      {"authorization", std::string("Bearer ") + kOperatorToken},
      {"authorization", std::string("Bearer ") + kAlphaToken}};
  const Status s = authorizer.AuthorizeMetadata(MetadataOf(storage), Rpc::kQueryPlace);
  EXPECT_EQ(s.code(), StatusCode::kUnauthenticated);
  EXPECT_EQ(s.message(), "more than one authorization metadata entry");
}

TEST(TokenAuthorizerTest, EachRoleCallsExactlyTheRpcsOfTheTable) {
  const TokenAuthorizer authorizer = FleetAuthorizer();
  const std::map<Rpc, std::pair<bool, bool>> robot_and_operator_may = {
      {Rpc::kSubmitImage, {true, false}}, {Rpc::kStreamFrames, {true, false}}, {Rpc::kQueryPlace, {true, true}},
      {Rpc::kListLoops, {false, true}},   {Rpc::kWatchLoops, {false, true}},   {Rpc::kGetScene, {false, true}},
      {Rpc::kGetStats, {false, true}},   {Rpc::kForgetScenes, {false, true}}};
  for (const auto& [rpc, may] : robot_and_operator_may) {
    const Status robot = AuthorizeWith(authorizer, std::string("Bearer ") + kAlphaToken, rpc);
    const Status op = AuthorizeWith(authorizer, std::string("Bearer ") + kOperatorToken, rpc);
    EXPECT_EQ(robot.code(), may.first ? StatusCode::kOk : StatusCode::kPermissionDenied) << RpcName(rpc);
    EXPECT_EQ(op.code(), may.second ? StatusCode::kOk : StatusCode::kPermissionDenied) << RpcName(rpc);
  }
  EXPECT_EQ(AuthorizeWith(authorizer, std::string("Bearer ") + kOperatorToken, Rpc::kSubmitImage).message(),
            "the token of operator night-shift may not call SubmitImage");
  EXPECT_EQ(AuthorizeWith(authorizer, std::string("Bearer ") + kAlphaToken, Rpc::kGetScene).message(),
            "the token of robot alpha may not call GetScene");
}

TEST(TokenAuthorizerTest, ARobotTokenSubmitsOnlyForItsOwnRobot) {
  const TokenAuthorizer authorizer = FleetAuthorizer();
  const std::string alpha = std::string("Bearer ") + kAlphaToken;
  EXPECT_TRUE(AuthorizeWith(authorizer, alpha, Rpc::kSubmitImage, "alpha").ok());
  EXPECT_TRUE(AuthorizeWith(authorizer, alpha, Rpc::kStreamFrames, "alpha").ok());
  EXPECT_TRUE(AuthorizeWith(authorizer, alpha, Rpc::kStreamFrames).ok());  // the start of a stream names no robot
  for (const Rpc rpc : {Rpc::kSubmitImage, Rpc::kStreamFrames}) {
    const Status s = AuthorizeWith(authorizer, alpha, rpc, "bravo");
    EXPECT_EQ(s.code(), StatusCode::kPermissionDenied);
    EXPECT_EQ(s.message(), "token of robot alpha cannot submit frames of robot bravo");
  }
  EXPECT_EQ(AuthorizeWith(authorizer, std::string("Bearer ") + kBravoToken, Rpc::kSubmitImage, "alpha").message(),
            "token of robot bravo cannot submit frames of robot alpha");
}

TEST(TokenAuthorizerTest, AnInvalidRobotIdIsNotEchoed) {
  const TokenAuthorizer authorizer = FleetAuthorizer();
  const Status s = AuthorizeWith(authorizer, std::string("Bearer ") + kAlphaToken, Rpc::kSubmitImage,
                                 "alpha\n2026-12-15 fake log line");
  EXPECT_EQ(s.code(), StatusCode::kPermissionDenied);
  EXPECT_EQ(s.message(), "token of robot alpha cannot submit frames of another robot");
}

TEST(TokenAuthorizerTest, TheRobotIdMattersOnlyForSubmissions) {
  const TokenAuthorizer authorizer = FleetAuthorizer();
  EXPECT_TRUE(AuthorizeWith(authorizer, std::string("Bearer ") + kAlphaToken, Rpc::kQueryPlace, "bravo").ok());
  EXPECT_TRUE(AuthorizeWith(authorizer, std::string("Bearer ") + kOperatorToken, Rpc::kListLoops, "bravo").ok());
}

// --- the file -------------------------------------------------------------------

class TokenFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("placerec-auth-test-" + std::to_string(getpid()) + "-" + std::to_string(std::random_device()()));
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  std::string Write(const std::string& name, const std::string& text) {
    const std::filesystem::path path = dir_ / name;
    std::ofstream(path) << text;
    std::filesystem::permissions(path, std::filesystem::perms::owner_read | std::filesystem::perms::owner_write);
    return path.string();
  }

  std::filesystem::path dir_;
};

TEST_F(TokenFileTest, NoFileTurnsAuthorizationOff) {
  const Result<TokenAuthorizer> authorizer = LoadTokenAuthorizer("");
  ASSERT_TRUE(authorizer.ok());
  EXPECT_FALSE(authorizer->enabled());
}

TEST_F(TokenFileTest, AGoodFileTurnsItOn) {
  const Result<TokenAuthorizer> authorizer = LoadTokenAuthorizer(Write("tokens", kTokenFile));
  ASSERT_TRUE(authorizer.ok()) << authorizer.status().ToString();
  EXPECT_TRUE(authorizer->enabled());
  EXPECT_TRUE(AuthorizeWith(*authorizer, std::string("Bearer ") + kOperatorToken, Rpc::kGetStats).ok());
}

TEST_F(TokenFileTest, AMissingFileIsNotFound) {
  const Result<TokenAuthorizer> authorizer = LoadTokenAuthorizer((dir_ / "absent").string());
  ASSERT_FALSE(authorizer.ok());
  EXPECT_EQ(authorizer.status().code(), StatusCode::kNotFound);
}

TEST_F(TokenFileTest, AFileWithoutTokensIsRefused) {
  const std::string path = Write("tokens", "# to be filled\n");
  const Result<TokenAuthorizer> authorizer = LoadTokenAuthorizer(path);
  ASSERT_FALSE(authorizer.ok());
  EXPECT_EQ(authorizer.status().message(), "tokens file " + path + " holds no token");
}

TEST_F(TokenFileTest, AParseErrorNamesTheFileAndTheLine) {
  const std::string path = Write("tokens", "alpha-token-0123456789 alpha robot\nsecret-short bravo robot\n");
  const Result<TokenAuthorizer> authorizer = LoadTokenAuthorizer(path);
  ASSERT_FALSE(authorizer.ok());
  EXPECT_EQ(authorizer.status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(authorizer.status().message(), "tokens file " + path + ": line 2: token is shorter than 16 characters");
}

// What nginx's auth_request is answered from (server/web_routes.cc, /auth/grpc).
TEST(RpcOfPathTest, NamesPlacerecMethodsOnly) {
  EXPECT_EQ(RpcOfPath("/placerec.v1.PlaceRecognition/SubmitImage"), Rpc::kSubmitImage);
  EXPECT_EQ(RpcOfPath("/placerec.v1.PlaceRecognition/GetStats"), Rpc::kGetStats);
  EXPECT_EQ(RpcOfPath("/placerec.v1.PlaceRecognition/Bogus"), std::nullopt);
  EXPECT_EQ(RpcOfPath("/placerec.v1.PlaceRecognition/SubmitImageX"), std::nullopt);
  EXPECT_EQ(RpcOfPath("/grpc.health.v1.Health/Check"), std::nullopt);
  EXPECT_EQ(RpcOfPath(""), std::nullopt);
}

TEST(AuthenticateMetadataTest, AnyKnownTokenOfEitherRole) {
  const TokenAuthorizer authorizer = FleetAuthorizer();
  const std::vector<std::pair<std::string, std::string>> robot = {{"authorization", std::string("Bearer ") + kAlphaToken}};
  const std::vector<std::pair<std::string, std::string>> op = {{"authorization", std::string("Bearer ") + kOperatorToken}};
  const std::vector<std::pair<std::string, std::string>> unknown = {{"authorization", "Bearer not-a-token-we-know"}};
  EXPECT_TRUE(authorizer.AuthenticateMetadata(MetadataOf(robot)).ok());
  EXPECT_TRUE(authorizer.AuthenticateMetadata(MetadataOf(op)).ok());
  EXPECT_EQ(authorizer.AuthenticateMetadata(MetadataOf(unknown)).code(), StatusCode::kUnauthenticated);
  EXPECT_EQ(authorizer.AuthenticateMetadata(CallMetadata{}).code(), StatusCode::kUnauthenticated);
  EXPECT_TRUE(TokenAuthorizer().AuthenticateMetadata(CallMetadata{}).ok()) << "authorization off";
}

}  // namespace
}  // namespace placerec::server
