#include "storage/blob_codec.h"

#include <cstring>
#include <string>

namespace placerec::storage {
namespace {

Status WrongSize(const char* what, std::size_t bytes, int rows, int row_bytes) {
  return Status(StatusCode::kDataLoss, std::string(what) + " blob has " + std::to_string(bytes) +
                                           " bytes, expected " + std::to_string(rows) + " x " +
                                           std::to_string(row_bytes));
}

}  // namespace

std::span<const std::uint8_t> DescriptorBytes(const cv::Mat& descriptors, std::vector<std::uint8_t>& scratch) {
  if (descriptors.empty()) return {};
  const std::size_t bytes = descriptors.total() * descriptors.elemSize();
  if (descriptors.isContinuous()) return {descriptors.ptr<std::uint8_t>(0), bytes};
  scratch.resize(bytes);
  for (int r = 0; r < descriptors.rows; ++r) {
    std::memcpy(scratch.data() + static_cast<std::size_t>(r) * kDescriptorBytes, descriptors.ptr<std::uint8_t>(r),
                kDescriptorBytes);
  }
  return scratch;
}

std::span<const std::uint8_t> KeypointBytes(const std::vector<cv::Point2f>& keypoints) {
  if (keypoints.empty()) return {};
  return {reinterpret_cast<const std::uint8_t*>(keypoints.data()), keypoints.size() * sizeof(cv::Point2f)};
}

Result<cv::Mat> DecodeDescriptors(std::span<const std::uint8_t> blob, int rows) {
  if (blob.size() != static_cast<std::size_t>(rows) * kDescriptorBytes) {
    return WrongSize("descriptor", blob.size(), rows, kDescriptorBytes);
  }
  if (rows == 0) return cv::Mat();
  cv::Mat descriptors(rows, kDescriptorBytes, CV_8U);
  std::memcpy(descriptors.data, blob.data(), blob.size());
  return descriptors;
}

Result<std::vector<cv::Point2f>> DecodeKeypoints(std::span<const std::uint8_t> blob, int rows) {
  if (blob.size() != static_cast<std::size_t>(rows) * kKeypointBytes) {
    return WrongSize("keypoint", blob.size(), rows, kKeypointBytes);
  }
  std::vector<cv::Point2f> keypoints(static_cast<std::size_t>(rows));
  if (rows > 0) std::memcpy(keypoints.data(), blob.data(), blob.size());
  return keypoints;
}

}  // namespace placerec::storage
