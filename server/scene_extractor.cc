#include "server/scene_extractor.h"

#include <spdlog/spdlog.h>

#include <span>

namespace placerec::server {

Result<Extraction> PipelineExtractor::Extract(std::string_view image, const ThumbnailOptions* thumbnail,
                                              Clock::time_point /*deadline*/) {
  const std::span<const std::uint8_t> bytes(reinterpret_cast<const std::uint8_t*>(image.data()), image.size());
  cv::Mat decoded;
  Result<SceneDescription> scene = pipeline_.DescribeEncoded(bytes, thumbnail != nullptr ? &decoded : nullptr);
  if (!scene.ok()) return scene.status();
  Extraction extraction{std::move(*scene), {}};
  if (thumbnail != nullptr) {
    Result<std::vector<std::uint8_t>> jpeg = EncodeThumbnail(decoded, *thumbnail);
    // A thumbnail is for operators only: a frame is never refused for it.
    if (jpeg.ok()) {
      extraction.thumbnail = std::move(*jpeg);
    } else {
      spdlog::warn("no thumbnail for a frame: {}", jpeg.status().ToString());
    }
  }
  return extraction;
}

ExtractorFactory PipelineExtractors(const PipelineOptions& options) {
  return [options] { return std::make_unique<PipelineExtractor>(options); };
}

}  // namespace placerec::server
