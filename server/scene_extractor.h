// Where a frame's scene description comes from (server/README.md "Two
// tiers"): the pipeline in this process, or the pool of extractor
// processes behind --extractors (server/remote_extractor.h). The frame
// processor's workers call one of these and share everything after it
// (decide, commit, apply).
//
//   std::unique_ptr<SceneExtractor> extractor = make_extractor();  // one per worker thread
//   Result<Extraction> e = extractor->Extract(jpeg, &thumbnail_options, deadline);
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string_view>
#include <vector>

#include "core/scene.h"
#include "core/segmentation/pipeline.h"
#include "core/status.h"
#include "core/thumbnail.h"

namespace placerec::server {

using Clock = std::chrono::steady_clock;

// A frame's description and, when asked for, its JPEG thumbnail.
struct Extraction {
  SceneDescription scene;
  std::vector<std::uint8_t> thumbnail;  // empty when not asked for or not encodable
};

// Thread-compatible: each worker thread owns its own.
class SceneExtractor {
 public:
  virtual ~SceneExtractor() = default;
  // Describes validated JPEG/PNG bytes; a thumbnail too when `thumbnail` is
  // given (a frame is never refused for its thumbnail). InvalidArgument for
  // bytes the decoder refuses; DEADLINE_EXCEEDED past `deadline` (where the
  // extractor can tell); others as each implementation says.
  virtual Result<Extraction> Extract(std::string_view image, const ThumbnailOptions* thumbnail,
                                     Clock::time_point deadline) = 0;
};

// Makes one extractor per worker thread.
using ExtractorFactory = std::function<std::unique_ptr<SceneExtractor>()>;

// The core pipeline in this process (the embedded default). The deadline is
// not consulted: the pipeline runs to its end once started.
class PipelineExtractor final : public SceneExtractor {
 public:
  explicit PipelineExtractor(const PipelineOptions& options) : pipeline_(options) {}
  Result<Extraction> Extract(std::string_view image, const ThumbnailOptions* thumbnail,
                             Clock::time_point deadline) override;

 private:
  Pipeline pipeline_;
};

ExtractorFactory PipelineExtractors(const PipelineOptions& options);

}  // namespace placerec::server
