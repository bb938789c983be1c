// TLS, mutual TLS and the token roles end to end: a real placerec-server on
// 127.0.0.1 with certificates this test makes with openssl (a CA, a server
// certificate for 127.0.0.1/localhost, client certificates of that CA and of
// another) and a tokens file, called over gRPC by each kind of caller.
#include <gtest/gtest.h>

#include <fstream>
#include <functional>
#include <map>

#include <grpcpp/grpcpp.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "grpc/health/v1/health.grpc.pb.h"
#include "server/auth.h"
#include "tests/server/server_test_support.h"
#include "tests/test_certificates.h"

namespace placerec::testing {
namespace {

namespace fs = std::filesystem;
using server::Rpc;

constexpr char kAlphaToken[] = "alpha-robot-token-3f9a1c07e2";
constexpr char kOperatorToken[] = "operator-token-8b24d6e05a17";
constexpr char kTokensFile[] =
    "# robots\n"
    "alpha-robot-token-3f9a1c07e2 alpha robot\n"
    "bravo-robot-token-c51e8a2d94 bravo robot\n"
    "# operators\n"
    "operator-token-8b24d6e05a17 night-shift operator\n";

constexpr Rpc kAllRpcs[] = {Rpc::kSubmitImage, Rpc::kStreamFrames, Rpc::kQueryPlace, Rpc::kListLoops,
                            Rpc::kWatchLoops,  Rpc::kGetScene,     Rpc::kGetStats,   Rpc::kForgetScenes};

void WriteText(const fs::path& path, const std::string& text) { std::ofstream(path) << text; }

std::shared_ptr<grpc::ChannelCredentials> TlsClient(const TestCertificates& certs, const fs::path& cert,
                                                    const fs::path& key) {
  grpc::SslCredentialsOptions options;
  options.pem_root_certs = ReadTextFile(certs.ca);
  if (!cert.empty()) {
    options.pem_cert_chain = ReadTextFile(cert);
    options.pem_private_key = ReadTextFile(key);
  }
  return grpc::SslCredentials(options);
}

std::shared_ptr<grpc::Channel> ChannelTo(const std::string& address,
                                         std::shared_ptr<grpc::ChannelCredentials> credentials) {
  grpc::ChannelArguments args;
  args.SetMaxSendMessageSize(64 << 20);
  // A fresh connection per channel: gRPC would otherwise share one between
  // channels of equal arguments, and each test wants its own handshake.
  args.SetInt(GRPC_ARG_USE_LOCAL_SUBCHANNEL_POOL, 1);
  return grpc::CreateCustomChannel(address, std::move(credentials), args);
}

// A 64x64 JPEG of noise: valid input for every image RPC, no data files needed.
std::string NoiseJpeg() {
  cv::Mat image(64, 64, CV_8UC3);
  cv::RNG random(7);
  random.fill(image, cv::RNG::UNIFORM, 0, 256);
  std::vector<std::uint8_t> bytes;
  cv::imencode(".jpg", image, bytes);
  return std::string(bytes.begin(), bytes.end());
}

// Each frame a second after the last: a robot's capture times must increase.
v1::SubmitImageRequest FrameOf(const std::string& robot) {
  static std::int64_t capture_time_us = 0;
  capture_time_us += 1'000'000;
  v1::SubmitImageRequest request;
  request.set_robot_id(robot);
  request.set_capture_time_us(capture_time_us);
  request.set_image(NoiseJpeg());
  return request;
}

// A context with a deadline far beyond what any call here takes (the tests
// assert codes, never times) and the caller's token, if any.
std::unique_ptr<grpc::ClientContext> CallerContext(const std::string& token) {
  std::unique_ptr<grpc::ClientContext> context = ContextWithDeadline(120);
  if (!token.empty()) context->AddMetadata("authorization", "Bearer " + token);
  return context;
}

// StreamFrames with the given frames; the stream's final status, the frame
// results in `results`.
grpc::Status StreamFrames(v1::PlaceRecognition::Stub& stub, const std::string& token,
                          const std::vector<v1::SubmitImageRequest>& frames, std::vector<v1::FrameResult>* results) {
  std::unique_ptr<grpc::ClientContext> context = CallerContext(token);
  auto stream = stub.StreamFrames(context.get());
  for (const v1::SubmitImageRequest& frame : frames) {
    if (!stream->Write(frame)) break;
  }
  stream->WritesDone();
  v1::FrameResult result;
  while (stream->Read(&result)) results->push_back(result);
  return stream->Finish();
}

// One call of `rpc` as the holder of `token` (none when empty). The requests
// are ones the RPC accepts, except WatchLoops' (from_loop_id -1): an open
// watch would never end, and INVALID_ARGUMENT shows the call got past
// authorization as well as OK would.
grpc::Status CallAs(v1::PlaceRecognition::Stub& stub, Rpc rpc, const std::string& token) {
  if (rpc == Rpc::kStreamFrames) {
    std::vector<v1::FrameResult> results;
    return StreamFrames(stub, token, {FrameOf("alpha")}, &results);
  }
  std::unique_ptr<grpc::ClientContext> context = CallerContext(token);
  switch (rpc) {
    case Rpc::kSubmitImage: {
      v1::SubmitImageResponse response;
      return stub.SubmitImage(context.get(), FrameOf("alpha"), &response);
    }
    case Rpc::kStreamFrames:
      break;  // above: a stream makes its own context
    case Rpc::kQueryPlace: {
      v1::QueryPlaceRequest request;
      request.set_image(NoiseJpeg());
      v1::QueryPlaceResponse response;
      return stub.QueryPlace(context.get(), request, &response);
    }
    case Rpc::kListLoops: {
      v1::ListLoopsResponse response;
      return stub.ListLoops(context.get(), v1::ListLoopsRequest(), &response);
    }
    case Rpc::kWatchLoops: {
      v1::WatchLoopsRequest request;
      request.set_from_loop_id(-1);
      auto reader = stub.WatchLoops(context.get(), request);
      v1::LoopEvent event;
      while (reader->Read(&event)) {
      }
      return reader->Finish();
    }
    case Rpc::kGetScene: {
      v1::GetSceneRequest request;
      request.set_scene_id(999'999);
      v1::GetSceneResponse response;
      return stub.GetScene(context.get(), request, &response);
    }
    case Rpc::kGetStats: {
      v1::GetStatsResponse response;
      return stub.GetStats(context.get(), v1::GetStatsRequest(), &response);
    }
    case Rpc::kForgetScenes: {
      v1::ForgetScenesRequest request;
      request.set_robot_id("nobody");  // a robot with no scene: nothing is deleted
      v1::ForgetScenesResponse response;
      return stub.ForgetScenes(context.get(), request, &response);
    }
  }
  return grpc::Status(grpc::StatusCode::INTERNAL, "unknown rpc");
}

// Past authorization: the RPC ran (OK) or refused the request itself.
bool Allowed(const grpc::Status& status) {
  return status.ok() || status.error_code() == grpc::StatusCode::INVALID_ARGUMENT ||
         status.error_code() == grpc::StatusCode::NOT_FOUND;
}

bool RobotMay(Rpc rpc) { return rpc == Rpc::kSubmitImage || rpc == Rpc::kStreamFrames || rpc == Rpc::kQueryPlace; }
bool OperatorMay(Rpc rpc) { return rpc != Rpc::kSubmitImage && rpc != Rpc::kStreamFrames; }

// Every caller against every RPC, as the role table of server/auth.h says.
void ExpectTheRoleTable(v1::PlaceRecognition::Stub& stub) {
  for (const Rpc rpc : kAllRpcs) {
    SCOPED_TRACE(server::RpcName(rpc));
    EXPECT_EQ(CallAs(stub, rpc, "").error_code(), grpc::StatusCode::UNAUTHENTICATED);
    EXPECT_EQ(CallAs(stub, rpc, "not-a-token-of-this-server").error_code(), grpc::StatusCode::UNAUTHENTICATED);
    const grpc::Status robot = CallAs(stub, rpc, kAlphaToken);
    const grpc::Status op = CallAs(stub, rpc, kOperatorToken);
    if (RobotMay(rpc)) {
      EXPECT_TRUE(Allowed(robot)) << robot.error_code() << " " << robot.error_message();
    } else {
      EXPECT_EQ(robot.error_code(), grpc::StatusCode::PERMISSION_DENIED) << robot.error_message();
    }
    if (OperatorMay(rpc)) {
      EXPECT_TRUE(Allowed(op)) << op.error_code() << " " << op.error_message();
    } else {
      EXPECT_EQ(op.error_code(), grpc::StatusCode::PERMISSION_DENIED) << op.error_message();
    }
  }
}

class SecurityTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    certificates_dir_ = std::make_unique<TempDir>();
    const fs::path& dir = certificates_dir_->path();
    certificate_error_ = MakeTestCertificates(dir, certs_);
  }
  static void TearDownTestSuite() { certificates_dir_.reset(); }

  void SetUp() override {
    ASSERT_TRUE(certificate_error_.empty()) << "openssl failed:\n" << certificate_error_;
    WriteText(dir_.path() / "tokens", kTokensFile);
    fs::permissions(dir_.path() / "tokens", fs::perms::owner_read | fs::perms::owner_write);
  }

  // The arguments of a server on a database of this test, with the tokens.
  std::vector<std::string> ServerArgs(std::vector<std::string> transport) const {
    std::vector<std::string> args = {"--db", (dir_.path() / "s.db").string(), "--metrics-listen", "",
                                     "--tokens", (dir_.path() / "tokens").string()};
    args.insert(args.end(), transport.begin(), transport.end());
    return args;
  }
  std::vector<std::string> MutualTlsArgs() const {
    return ServerArgs({"--tls-cert", certs_.server_cert.string(), "--tls-key", certs_.server_key.string(),
                       "--tls-client-ca", certs_.ca.string()});
  }

  std::shared_ptr<grpc::Channel> MutualTlsChannel() const {
    return ChannelTo(server_.address(), TlsClient(certs_, certs_.client_cert, certs_.client_key));
  }

  static std::unique_ptr<TempDir> certificates_dir_;
  static std::string certificate_error_;
  static TestCertificates certs_;
  TempDir dir_;
  ServerProcess server_;
};

std::unique_ptr<TempDir> SecurityTest::certificates_dir_;
std::string SecurityTest::certificate_error_;
TestCertificates SecurityTest::certs_;

TEST_F(SecurityTest, MutualTlsRefusesAClientWithoutACertificate) {
  ASSERT_TRUE(server_.Start(MutualTlsArgs())) << server_.log();
  auto stub = v1::PlaceRecognition::NewStub(ChannelTo(server_.address(), TlsClient(certs_, {}, {})));
  const grpc::Status status = CallAs(*stub, Rpc::kGetStats, kOperatorToken);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::UNAVAILABLE) << status.error_message();
}

TEST_F(SecurityTest, MutualTlsRefusesACertificateOfAnotherAuthority) {
  ASSERT_TRUE(server_.Start(MutualTlsArgs())) << server_.log();
  auto stub = v1::PlaceRecognition::NewStub(
      ChannelTo(server_.address(), TlsClient(certs_, certs_.rogue_cert, certs_.rogue_key)));
  const grpc::Status status = CallAs(*stub, Rpc::kGetStats, kOperatorToken);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::UNAVAILABLE) << status.error_message();
}

TEST_F(SecurityTest, TlsRefusesAPlaintextClient) {
  ASSERT_TRUE(server_.Start(MutualTlsArgs())) << server_.log();
  auto stub = v1::PlaceRecognition::NewStub(ChannelTo(server_.address(), grpc::InsecureChannelCredentials()));
  const grpc::Status status = CallAs(*stub, Rpc::kGetStats, kOperatorToken);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::UNAVAILABLE) << status.error_message();
}

TEST_F(SecurityTest, EachRoleGetsTheCodesOfTheRoleTableOverMutualTls) {
  ASSERT_TRUE(server_.Start(MutualTlsArgs())) << server_.log();
  auto stub = v1::PlaceRecognition::NewStub(MutualTlsChannel());
  ExpectTheRoleTable(*stub);
  EXPECT_EQ(server_.log().find(kAlphaToken), std::string::npos) << "a token reached the log";
  EXPECT_EQ(server_.log().find(kOperatorToken), std::string::npos) << "a token reached the log";
}

TEST_F(SecurityTest, EachRoleGetsTheCodesOfTheRoleTableOverPlaintext) {
  ASSERT_TRUE(server_.Start(ServerArgs({"--insecure"}))) << server_.log();
  auto stub = v1::PlaceRecognition::NewStub(ChannelTo(server_.address(), grpc::InsecureChannelCredentials()));
  ExpectTheRoleTable(*stub);
}

TEST_F(SecurityTest, ARobotTokenCannotSubmitAsAnotherRobot) {
  ASSERT_TRUE(server_.Start(MutualTlsArgs())) << server_.log();
  auto stub = v1::PlaceRecognition::NewStub(MutualTlsChannel());
  v1::SubmitImageResponse response;
  const grpc::Status unary = stub->SubmitImage(CallerContext(kAlphaToken).get(), FrameOf("bravo"), &response);
  EXPECT_EQ(unary.error_code(), grpc::StatusCode::PERMISSION_DENIED);
  EXPECT_EQ(unary.error_message(), "token of robot alpha cannot submit frames of robot bravo");

  // In a stream the frame is refused and the stream goes on (the proto's
  // rule for a frame's own error): alpha's next frame is accepted.
  std::vector<v1::FrameResult> results;
  const grpc::Status stream = StreamFrames(*stub, kAlphaToken, {FrameOf("bravo"), FrameOf("alpha")}, &results);
  EXPECT_TRUE(stream.ok()) << stream.error_message();
  ASSERT_EQ(results.size(), 2u);
  ASSERT_TRUE(results[0].has_error());
  EXPECT_EQ(results[0].error().code(), static_cast<int>(grpc::StatusCode::PERMISSION_DENIED));
  EXPECT_EQ(results[0].error().message(), "token of robot alpha cannot submit frames of robot bravo");
  EXPECT_TRUE(results[1].has_result()) << results[1].error().message();
}

TEST_F(SecurityTest, StandardCallCredentialsCarryTheToken) {
  ASSERT_TRUE(server_.Start(MutualTlsArgs())) << server_.log();
  const auto credentials = grpc::CompositeChannelCredentials(
      TlsClient(certs_, certs_.client_cert, certs_.client_key), grpc::AccessTokenCredentials(kOperatorToken));
  auto stub = v1::PlaceRecognition::NewStub(ChannelTo(server_.address(), credentials));
  v1::GetStatsResponse stats;
  const grpc::Status status = stub->GetStats(ContextWithDeadline(120).get(), v1::GetStatsRequest(), &stats);
  EXPECT_TRUE(status.ok()) << status.error_code() << " " << status.error_message();
}

TEST_F(SecurityTest, TheHealthServiceNeedsNoToken) {
  ASSERT_TRUE(server_.Start(MutualTlsArgs())) << server_.log();
  auto health = grpc::health::v1::Health::NewStub(MutualTlsChannel());
  grpc::health::v1::HealthCheckResponse response;
  const grpc::Status status =
      health->Check(ContextWithDeadline(120).get(), grpc::health::v1::HealthCheckRequest(), &response);
  ASSERT_TRUE(status.ok()) << status.error_message();
  EXPECT_EQ(response.status(), grpc::health::v1::HealthCheckResponse::SERVING);
}

TEST_F(SecurityTest, ABadTokensFileStopsTheServerWithoutPrintingTheToken) {
  WriteText(dir_.path() / "tokens", "alpha-robot-token-3f9a1c07e2 alpha robot\nshort-secret bravo robot\n");
  EXPECT_FALSE(server_.Start(MutualTlsArgs()));
  const std::string log = server_.log();
  EXPECT_NE(log.find("line 2: token is shorter than 16 characters"), std::string::npos) << log;
  EXPECT_EQ(log.find("short-secret"), std::string::npos) << log;
  EXPECT_EQ(log.find(kAlphaToken), std::string::npos) << log;
}

}  // namespace
}  // namespace placerec::testing
