// PLACEREC_OPENCV_THREADS: unset does nothing, an integer sets OpenCV's
// thread count, anything else is refused with nothing set.
#include "core/opencv_threads.h"

#include <cstdlib>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

namespace placerec {
namespace {

class OpenCvThreadsTest : public ::testing::Test {
 protected:
  void TearDown() override {
    unsetenv("PLACEREC_OPENCV_THREADS");
    cv::setNumThreads(-1);  // OpenCV's default again
  }
};

TEST_F(OpenCvThreadsTest, UnsetOrEmptyChangesNothing) {
  unsetenv("PLACEREC_OPENCV_THREADS");
  const int before = cv::getNumThreads();
  Result<std::optional<int>> applied = ApplyOpenCvThreadsFromEnvironment();
  ASSERT_TRUE(applied.ok());
  EXPECT_FALSE(applied->has_value());
  setenv("PLACEREC_OPENCV_THREADS", "", 1);
  applied = ApplyOpenCvThreadsFromEnvironment();
  ASSERT_TRUE(applied.ok());
  EXPECT_FALSE(applied->has_value());
  EXPECT_EQ(cv::getNumThreads(), before);
}

TEST_F(OpenCvThreadsTest, AnIntegerSetsTheThreadCount) {
  setenv("PLACEREC_OPENCV_THREADS", "1", 1);
  const Result<std::optional<int>> applied = ApplyOpenCvThreadsFromEnvironment();
  ASSERT_TRUE(applied.ok()) << applied.status().ToString();
  EXPECT_EQ(applied->value_or(-1), 1);
  EXPECT_EQ(cv::getNumThreads(), 1);
}

TEST_F(OpenCvThreadsTest, AnythingElseIsRefusedAndSetsNothing) {
  cv::setNumThreads(2);
  for (const char* bad : {"two", "3x", "-1", "5000"}) {
    setenv("PLACEREC_OPENCV_THREADS", bad, 1);
    const Result<std::optional<int>> applied = ApplyOpenCvThreadsFromEnvironment();
    ASSERT_FALSE(applied.ok()) << bad;
    EXPECT_EQ(applied.status().code(), StatusCode::kInvalidArgument);
    EXPECT_NE(applied.status().message().find(bad), std::string::npos) << applied.status().message();
    EXPECT_EQ(cv::getNumThreads(), 2) << bad;
  }
}

}  // namespace
}  // namespace placerec
