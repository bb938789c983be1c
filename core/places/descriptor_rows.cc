// DescriptorRows (descriptor_distance.h): descriptor rows in the form the
// kernel in use reads, with their norms.
#include <algorithm>

#include "core/places/descriptor_kernels.h"

namespace placerec {

using distance_kernels::PaddedRows;

void DescriptorRows::Resize(int rows) {
  const int padded = PaddedRows(rows);
  const std::size_t values = static_cast<std::size_t>(padded) * kDescriptorLength;
  if (form_ == Form::kBytes) {
    bytes_.resize(values, 0);
    shifted_norms_.resize(static_cast<std::size_t>(padded), 0);
  } else {
    values_.resize(values, 0);
  }
  squared_norms_.resize(static_cast<std::size_t>(padded), 0);
}

void DescriptorRows::Append(const cv::Mat& descriptors) {
  CV_Assert(descriptors.empty() || (descriptors.type() == CV_8U && descriptors.cols == kDescriptorLength));
  if (descriptors.rows == 0) return;
  Resize(rows_ + descriptors.rows);
  for (int r = 0; r < descriptors.rows; ++r) {
    const std::uint8_t* src = descriptors.ptr<std::uint8_t>(r);
    const auto at = static_cast<std::size_t>(rows_ + r);
    std::int32_t norm = 0, sum = 0;
    for (int k = 0; k < kDescriptorLength; ++k) {
      norm += src[k] * src[k];
      sum += src[k];
    }
    squared_norms_[at] = norm;
    if (form_ == Form::kBytes) {
      std::copy_n(src, kDescriptorLength, bytes_.data() + at * kDescriptorLength);
      shifted_norms_[at] = norm - 256 * sum;
    } else {
      std::copy_n(src, kDescriptorLength, values_.data() + at * kDescriptorLength);
    }
  }
  rows_ += descriptors.rows;
}

DescriptorRows RowsOf(const cv::Mat& descriptors) {
  DescriptorRows rows;
  rows.Append(descriptors);
  return rows;
}

void DescriptorRows::AppendRow(const DescriptorRows& other, int row) {
  Resize(rows_ + 1);
  const auto at = static_cast<std::size_t>(rows_);
  const std::int32_t norm = other.squared_norms()[row];
  squared_norms_[at] = norm;
  if (other.form_ == form_) {  // a copy, as the cells' and the gathered rows make by the thousand
    if (form_ == Form::kBytes) {
      std::copy_n(other.byte_row(row), kDescriptorLength, bytes_.data() + at * kDescriptorLength);
      shifted_norms_[at] = other.shifted_norms_[static_cast<std::size_t>(row)];
    } else {
      std::copy_n(other.row(row), kDescriptorLength, values_.data() + at * kDescriptorLength);
    }
  } else if (form_ == Form::kBytes) {
    std::uint8_t* dst = bytes_.data() + at * kDescriptorLength;
    std::int32_t sum = 0;
    for (int k = 0; k < kDescriptorLength; ++k) {
      dst[k] = static_cast<std::uint8_t>(other.value(row, k));
      sum += dst[k];
    }
    shifted_norms_[at] = norm - 256 * sum;
  } else {
    std::int16_t* dst = values_.data() + at * kDescriptorLength;
    for (int k = 0; k < kDescriptorLength; ++k) dst[k] = static_cast<std::int16_t>(other.value(row, k));
  }
  ++rows_;
}

void DescriptorRows::Reserve(int rows) {
  const int padded = PaddedRows(rows);
  if (form_ == Form::kBytes) {
    bytes_.reserve(static_cast<std::size_t>(padded) * kDescriptorLength);
    shifted_norms_.reserve(static_cast<std::size_t>(padded));
  } else {
    values_.reserve(static_cast<std::size_t>(padded) * kDescriptorLength);
  }
  squared_norms_.reserve(static_cast<std::size_t>(padded));
}

DescriptorRows DescriptorRows::InForm(Form form) const {
  if (form == form_) return *this;
  DescriptorRows copy(form);
  copy.Reserve(rows_);
  for (int r = 0; r < rows_; ++r) copy.AppendRow(*this, r);
  return copy;
}

}  // namespace placerec
