// An extractor that answers malformed descriptions (server/README.md "Two
// tiers"): an index server whose --extractors is an in-test gRPC server on
// 127.0.0.1 answering a real frame's description, corrupted one way per
// frame. Every corrupted answer fails its frame with INTERNAL and stores
// nothing; the unmodified answer is then stored, so the harness itself works.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <mutex>

#include <grpcpp/grpcpp.h>
#include <grpcpp/health_check_service_interface.h>

#include "server/convert.h"
#include "server/scene_extractor.h"
#include "tests/server/server_test_support.h"
#include "tests/test_data.h"

namespace placerec::testing {
namespace {

using Corruption = std::function<void(v1::DescribeResponse&)>;

// Answers every Describe with `valid` after the current corruption, or
// with the status of the current failure.
class HostileExtractor final : public v1::Extractor::Service {
 public:
  explicit HostileExtractor(v1::DescribeResponse valid) : valid_(std::move(valid)) {}

  void Set(Corruption corrupt, grpc::Status status = grpc::Status::OK) {
    std::lock_guard lock(mutex_);
    corrupt_ = std::move(corrupt);
    status_ = std::move(status);
  }

  grpc::Status Describe(grpc::ServerContext*, const v1::DescribeRequest*, v1::DescribeResponse* response) override {
    std::lock_guard lock(mutex_);
    if (!status_.ok()) return status_;
    *response = valid_;
    if (corrupt_) corrupt_(*response);
    return grpc::Status::OK;
  }

 private:
  const v1::DescribeResponse valid_;
  std::mutex mutex_;
  Corruption corrupt_;                        // guarded by mutex_
  grpc::Status status_ = grpc::Status::OK;    // guarded by mutex_
};

// A real frame's description as an extractor answers it, thumbnail included.
v1::DescribeResponse ValidAnswer(const std::string& image) {
  server::PipelineExtractor extractor{PipelineOptions{}};
  const ThumbnailOptions thumbnail;
  Result<server::Extraction> extraction = extractor.Extract(image, &thumbnail, {});
  EXPECT_TRUE(extraction.ok()) << extraction.status().ToString();
  v1::DescribeResponse answer;
  if (extraction.ok()) server::ToProto(*extraction, &answer);
  return answer;
}

int NonSalientRegion(const v1::DescribeResponse& r) {
  for (int i = 0; i < r.regions_size(); ++i) {
    if (!r.regions(i).salient()) return i;
  }
  return -1;
}

std::vector<std::pair<std::string, Corruption>> Corruptions() {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  return {
      {"descriptors a byte short", [](auto& r) { r.mutable_descriptors()->pop_back(); }},
      {"no descriptors", [](auto& r) { r.clear_descriptors(); }},
      {"a keypoint_y missing", [](auto& r) { r.mutable_keypoint_y()->RemoveLast(); }},
      {"object_of_keypoint one short", [](auto& r) { r.mutable_object_of_keypoint()->RemoveLast(); }},
      {"a keypoint of an unknown object", [](auto& r) { r.set_object_of_keypoint(0, r.objects_size()); }},
      {"a keypoint's object below -1", [](auto& r) { r.set_object_of_keypoint(0, -2); }},
      {"a NaN keypoint", [nan](auto& r) { r.set_keypoint_x(0, nan); }},
      {"a keypoint outside the frame", [](auto& r) { r.set_keypoint_y(0, static_cast<float>(r.height() + 50)); }},
      {"a frame of 100000 px", [](auto& r) { r.set_width(100000); }},
      {"a frame of no size", [](auto& r) { r.set_height(0); }},
      {"an empty answer", [](auto& r) { r.Clear(); }},
      {"an object of an unknown region", [](auto& r) { r.mutable_objects(0)->set_region(r.regions_size()); }},
      {"an object of a non-salient region", [](auto& r) { r.mutable_objects(0)->set_region(NonSalientRegion(r)); }},
      {"two objects of one region", [](auto& r) { r.mutable_objects(1)->set_region(r.objects(0).region()); }},
      {"an object's box outside the frame", [](auto& r) { r.mutable_objects(0)->mutable_box()->set_x(r.width()); }},
      {"a NaN saliency", [](auto& r) { r.mutable_objects(0)->set_saliency(std::nan("")); }},
      {"a negative region area", [](auto& r) { r.mutable_regions(0)->set_area(-1.0); }},
      {"a region of an unknown kind", [](auto& r) { r.mutable_regions(0)->set_kind(static_cast<v1::DescribedRegion::Kind>(99)); }},
      {"more regions than superpixels", [](auto& r) { r.set_superpixels(1); }},
      {"a thumbnail that is no JPEG", [](auto& r) { r.set_thumbnail_jpeg(std::string(2000, 'x')); }},
      {"a thumbnail of 100 KB", [](auto& r) { r.mutable_thumbnail_jpeg()->append(100 << 10, '\0'); }},
  };
}

TEST(HostileExtractor, MalformedDescriptionsFailTheirFramesAndStoreNothing) {
  PLACEREC_REQUIRE_DATA();
  const std::vector<SequenceFrame> frames = LoadSequence("strecha-768/castle-P30");
  ASSERT_FALSE(frames.empty());
  v1::SubmitImageRequest request = FrameRequestOf(frames[0]);
  const v1::DescribeResponse valid = ValidAnswer(request.image());
  ASSERT_GE(valid.objects_size(), 2);
  ASSERT_GE(NonSalientRegion(valid), 0);

  HostileExtractor hostile(valid);
  grpc::EnableDefaultHealthCheckService(true);
  grpc::ServerBuilder builder;
  int port = 0;
  builder.AddListeningPort("127.0.0.1:0", grpc::InsecureServerCredentials(), &port);
  builder.RegisterService(&hostile);
  std::unique_ptr<grpc::Server> extractor = builder.BuildAndStart();
  ASSERT_TRUE(extractor != nullptr && port > 0);
  extractor->GetHealthCheckService()->SetServingStatus("placerec.v1.Extractor", true);

  TempDir dir;
  ServerProcess index;
  ASSERT_TRUE(index.Start({"--db", (dir.path() / "hostile.db").string(), "--extractors",
                           "ipv4:127.0.0.1:" + std::to_string(port)}))
      << index.log();
  auto stub = Connect(index.address());
  std::int64_t capture_time_us = request.capture_time_us();
  const auto submit = [&] {
    request.set_capture_time_us(++capture_time_us);  // a new frame each time
    v1::SubmitImageResponse response;
    return stub->SubmitImage(ContextWithDeadline(30).get(), request, &response);
  };
  for (const auto& [what, corrupt] : Corruptions()) {
    hostile.Set(corrupt);
    const grpc::Status status = submit();
    EXPECT_TRUE(status.error_code() == grpc::StatusCode::INTERNAL ||
                status.error_code() == grpc::StatusCode::FAILED_PRECONDITION)
        << what << ": " << status.error_code() << " " << status.error_message();
    EXPECT_NE(status.error_message().find("malformed"), std::string::npos) << what << ": " << status.error_message();
  }
  hostile.Set({}, grpc::Status(grpc::StatusCode::UNIMPLEMENTED, "no such method here"));
  EXPECT_EQ(submit().error_code(), grpc::StatusCode::INTERNAL) << "an extractor failing with UNIMPLEMENTED";

  v1::GetStatsResponse stats;
  ASSERT_TRUE(stub->GetStats(ContextWithDeadline(10).get(), v1::GetStatsRequest(), &stats).ok());
  EXPECT_EQ(stats.scenes(), 0) << "a malformed description was stored";

  hostile.Set({});
  const grpc::Status stored = submit();
  EXPECT_TRUE(stored.ok()) << stored.error_message();
  ASSERT_TRUE(stub->GetStats(ContextWithDeadline(10).get(), v1::GetStatsRequest(), &stats).ok());
  EXPECT_EQ(stats.scenes(), 1) << "the unmodified description is stored";
  EXPECT_EQ(index.Terminate(), 0) << index.log();
  extractor->Shutdown();
}

}  // namespace
}  // namespace placerec::testing
