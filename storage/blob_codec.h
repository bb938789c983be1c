// How descriptors and keypoints are laid out in the object_features blobs:
// descriptors as rows of 128 bytes (SIFT's values, CV_8U), keypoints as
// (x, y) float32 pairs, little-endian, one per descriptor row. The bytes
// are bound and read in place: no conversion on either side.
//
// Thread-compatible functions.
#pragma once

#include <bit>
#include <cstdint>
#include <span>
#include <vector>

#include <opencv2/core.hpp>

#include "core/status.h"

namespace placerec::storage {

static_assert(std::endian::native == std::endian::little,
              "the keypoint blobs are little-endian float32 pairs, bound and read in place");
static_assert(sizeof(cv::Point2f) == 2 * sizeof(float), "cv::Point2f must be two packed floats");

inline constexpr int kDescriptorBytes = 128;
inline constexpr int kKeypointBytes = static_cast<int>(sizeof(cv::Point2f));

// The descriptor matrix's bytes (CV_8U, 128 columns, checked by the caller);
// copied into `scratch` only when the matrix is not continuous.
std::span<const std::uint8_t> DescriptorBytes(const cv::Mat& descriptors, std::vector<std::uint8_t>& scratch);

std::span<const std::uint8_t> KeypointBytes(const std::vector<cv::Point2f>& keypoints);

// DATA_LOSS when the blob does not hold `rows` rows.
Result<cv::Mat> DecodeDescriptors(std::span<const std::uint8_t> blob, int rows);
Result<std::vector<cv::Point2f>> DecodeKeypoints(std::span<const std::uint8_t> blob, int rows);

}  // namespace placerec::storage
