#include "clients/grpc_client.h"

#include <gtest/gtest.h>

namespace placerec::cli {
namespace {

TEST(GrpcClientTest, CodeNamesAreTheCanonicalOnes) {
  EXPECT_EQ(GrpcCodeName(0), "OK");
  EXPECT_EQ(GrpcCodeName(3), "INVALID_ARGUMENT");
  EXPECT_EQ(GrpcCodeName(7), "PERMISSION_DENIED");
  EXPECT_EQ(GrpcCodeName(8), "RESOURCE_EXHAUSTED");
  EXPECT_EQ(GrpcCodeName(16), "UNAUTHENTICATED");
  EXPECT_EQ(GrpcCodeName(17), "CODE_17");
  EXPECT_EQ(GrpcCodeName(-1), "CODE_-1");
}

TEST(GrpcClientTest, ServerTextIsMadeSafeForATerminal) {
  EXPECT_EQ(SanitizeForTerminal("plain"), "plain");
  EXPECT_EQ(SanitizeForTerminal("a\nb\x1b[2Jc\x7f"), "a?b?[2Jc?");
  EXPECT_EQ(SanitizeForTerminal(std::string(500, 'x'), 10), "xxxxxxxxxx...");
}

ConnectionFlags Flags() {
  ConnectionFlags flags;
  flags.server = "127.0.0.1:1";
  return flags;
}

TEST(GrpcClientTest, WrongFlagCombinationsAreUsageErrors) {
  ConnectionFlags cert_alone = Flags();
  cert_alone.cert_file = "/dev/null";
  EXPECT_EQ(Connection::Open(cert_alone).status().code(), StatusCode::kInvalidArgument);
  ConnectionFlags key_and_cert = Flags();
  key_and_cert.cert_file = key_and_cert.key_file = "/dev/null";
  EXPECT_EQ(Connection::Open(key_and_cert).status().code(), StatusCode::kInvalidArgument)
      << "mTLS needs --ca";
  ConnectionFlags spaced = Flags();
  spaced.token = "two words";
  const Result<Connection> refused = Connection::Open(spaced);
  EXPECT_EQ(refused.status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(refused.status().message().find("two words"), std::string::npos)
      << "the token must not be echoed";
  ConnectionFlags no_server = Flags();
  no_server.server.clear();
  EXPECT_EQ(Connection::Open(no_server).status().code(), StatusCode::kInvalidArgument);
  ConnectionFlags not_pem = Flags();
  not_pem.ca_file = "/dev/null";
  EXPECT_EQ(Connection::Open(not_pem).status().code(), StatusCode::kNotFound);
  EXPECT_TRUE(Connection::Open(Flags()).ok());
}

TEST(GrpcClientTest, FailuresReadAsOneLine) {
  const Result<Connection> c = Connection::Open(Flags());
  ASSERT_TRUE(c.ok());
  EXPECT_EQ(DescribeRpcFailure(*c, grpc::Status(grpc::StatusCode::UNAVAILABLE, "connection refused")),
            "cannot reach server 127.0.0.1:1: connection refused");
  EXPECT_EQ(DescribeRpcFailure(*c, grpc::Status(grpc::StatusCode::PERMISSION_DENIED, "robot r2\nonly")),
            "server refused: PERMISSION_DENIED: robot r2?only");
  EXPECT_EQ(DescribeRpcFailure(*c, grpc::Status(grpc::StatusCode::DEADLINE_EXCEEDED, "")),
            "cannot reach server 127.0.0.1:1: no connection within 30 s");
}

TEST(GrpcClientTest, RunCatchingTurnsExceptionsIntoExitCode1) {
  EXPECT_EQ(RunCatching("t", [] { return 0; }), 0);
  EXPECT_EQ(RunCatching("t", []() -> int { throw std::runtime_error("boom"); }), 1);
}

}  // namespace
}  // namespace placerec::cli
