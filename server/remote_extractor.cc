#include "server/remote_extractor.h"

#include <spdlog/spdlog.h>

#include <algorithm>

#include <grpcpp/create_channel.h>
#include <grpcpp/security/credentials.h>
#include <grpcpp/support/channel_arguments.h>

#include "server/credentials.h"

namespace placerec::server {
namespace {

constexpr char kExtractorService[] = "placerec.v1.Extractor";
// A restarted extractor is back in the rotation within this long (gRPC's
// default reconnect backoff grows to 120 s).
constexpr int kMaxReconnectBackoffMs = 2000;
constexpr int kInitialReconnectBackoffMs = 200;

Result<std::shared_ptr<grpc::ChannelCredentials>> ChannelCredentials(const ExtractorPoolOptions& options) {
  if (options.ca_file.empty()) return grpc::InsecureChannelCredentials();
  grpc::SslCredentialsOptions ssl;
  Result<std::string> ca = ReadPem(options.ca_file);
  if (!ca.ok()) return ca.status();
  ssl.pem_root_certs = std::move(*ca);
  if (!options.cert_file.empty()) {
    Result<std::string> cert = ReadPem(options.cert_file);
    if (!cert.ok()) return cert.status();
    Result<std::string> key = ReadPem(options.key_file);
    if (!key.ok()) return key.status();
    ssl.pem_cert_chain = std::move(*cert);
    ssl.pem_private_key = std::move(*key);
  }
  return grpc::SslCredentials(ssl);
}

// The extractor's status as the frame's: the image's own faults and the
// pool's transient states keep their codes; anything else is the
// extractor's failure, INTERNAL.
Status FrameStatusOf(const grpc::Status& status) {
  const std::string message = status.error_message();
  switch (status.error_code()) {
    case grpc::StatusCode::INVALID_ARGUMENT: return InvalidArgumentError(message);
    case grpc::StatusCode::DEADLINE_EXCEEDED:
      return Status(StatusCode::kDeadlineExceeded, "no extractor answered in time: " + message);
    case grpc::StatusCode::UNAVAILABLE:
      return Status(StatusCode::kUnavailable, "no extractor of the pool could take the frame: " + message);
    case grpc::StatusCode::RESOURCE_EXHAUSTED: return ResourceExhaustedError("the extractor pool is full: " + message);
    case grpc::StatusCode::CANCELLED: return Status(StatusCode::kCancelled, "extraction cancelled: " + message);
    default:
      return InternalError("the extractor failed (code " + std::to_string(status.error_code()) + "): " + message);
  }
}

// One worker's view of the pool: a stub on the shared channel.
class RemoteExtractor final : public SceneExtractor {
 public:
  RemoteExtractor(const std::shared_ptr<grpc::Channel>& channel, const DescriptionLimits& limits, double timeout_s)
      : stub_(v1::Extractor::NewStub(channel)), limits_(limits), timeout_s_(timeout_s) {}

  Result<Extraction> Extract(std::string_view image, const ThumbnailOptions* thumbnail,
                             Clock::time_point deadline) override {
    v1::DescribeRequest request;
    request.set_image(image.data(), image.size());
    request.set_thumbnail_side(thumbnail != nullptr ? thumbnail->max_side : 0);
    grpc::ClientContext context;
    context.set_deadline(CallDeadline(deadline));
    v1::DescribeResponse response;
    const grpc::Status status = stub_->Describe(&context, request, &response);
    if (!status.ok()) return FrameStatusOf(status);
    DescriptionLimits limits = limits_;
    limits.thumbnail = thumbnail;
    Result<Extraction> extraction = FromProto(response, limits);
    if (!extraction.ok()) {
      spdlog::error("extractor {} answered a malformed description: {}", context.peer(),
                    extraction.status().message());
      return InternalError("the extractor " + context.peer() + " answered a malformed description (" +
                           extraction.status().message() + "); frame not stored");
    }
    return extraction;
  }

 private:
  std::chrono::system_clock::time_point CallDeadline(Clock::time_point caller) const {
    const auto timeout = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(timeout_s_));
    const Clock::time_point now = Clock::now();
    const Clock::duration remaining = caller - now < timeout ? caller - now : timeout;
    return std::chrono::system_clock::now() +
           std::chrono::duration_cast<std::chrono::system_clock::duration>(remaining);
  }

  std::unique_ptr<v1::Extractor::Stub> stub_;
  const DescriptionLimits limits_;
  const double timeout_s_;
};

}  // namespace

Status ExtractorPoolOptions::Validate() const {
  if (target.empty()) return Status::Ok();
  if (!(call_timeout_s > 0.0 && call_timeout_s <= 3600.0)) {
    return InvalidArgumentError("--extractor-timeout must be in (0, 3600] seconds");
  }
  if (max_attempts < 1 || max_attempts > 5) return InvalidArgumentError("--extractor-attempts must be in [1, 5]");
  if (!insecure && ca_file.empty()) {
    return InvalidArgumentError("--extractors needs --extractor-ca (TLS to the extractors) or --insecure (plaintext)");
  }
  if (cert_file.empty() != key_file.empty()) return InvalidArgumentError("--extractor-cert and --extractor-key go together");
  if (!cert_file.empty() && ca_file.empty()) return InvalidArgumentError("--extractor-cert needs --extractor-ca");
  return Status::Ok();
}

std::string ExtractorServiceConfig(const ExtractorPoolOptions& options) {
  const std::string service = std::string("{\"service\": \"") + kExtractorService + "\"}";
  // A single attempt needs no retry policy (gRPC requires maxAttempts >= 2 in one).
  const std::string retry = options.max_attempts < 2
                                ? ""
                                : ", \"retryPolicy\": {\"maxAttempts\": " + std::to_string(options.max_attempts) +
                                      ", \"initialBackoff\": \"0.05s\", \"maxBackoff\": \"0.5s\", "
                                      "\"backoffMultiplier\": 2, \"retryableStatusCodes\": [\"UNAVAILABLE\"]}";
  return std::string("{\"loadBalancingConfig\": [{\"round_robin\": {}}], ") +
         "\"healthCheckConfig\": {\"serviceName\": \"" + kExtractorService + "\"}, " +
         "\"methodConfig\": [{\"name\": [" + service + "], \"waitForReady\": true" + retry + "}]}";
}

Result<ExtractorFactory> RemoteExtractors(const ExtractorPoolOptions& options, const DescriptionLimits& limits,
                                          std::int64_t max_message_bytes) {
  Result<std::shared_ptr<grpc::ChannelCredentials>> credentials = ChannelCredentials(options);
  if (!credentials.ok()) return credentials.status();
  grpc::ChannelArguments args;
  const int message_bytes = static_cast<int>(max_message_bytes);
  args.SetMaxReceiveMessageSize(message_bytes);
  args.SetMaxSendMessageSize(message_bytes);
  args.SetServiceConfigJSON(ExtractorServiceConfig(options));
  args.SetInt(GRPC_ARG_ENABLE_RETRIES, 1);
  args.SetInt(GRPC_ARG_PER_RPC_RETRY_BUFFER_SIZE, message_bytes);
  args.SetInt(GRPC_ARG_INITIAL_RECONNECT_BACKOFF_MS, kInitialReconnectBackoffMs);
  args.SetInt(GRPC_ARG_MIN_RECONNECT_BACKOFF_MS, kInitialReconnectBackoffMs);
  args.SetInt(GRPC_ARG_MAX_RECONNECT_BACKOFF_MS, kMaxReconnectBackoffMs);
  std::shared_ptr<grpc::Channel> channel = grpc::CreateCustomChannel(options.target, *credentials, args);
  const double timeout_s = options.call_timeout_s;
  return ExtractorFactory([channel, limits, timeout_s] {
    return std::make_unique<RemoteExtractor>(channel, limits, timeout_s);
  });
}

}  // namespace placerec::server
