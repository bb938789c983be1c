// What `placerec eval` reads: a sequence of the shared data
// (../shared/data/README.md) and its ground truth, and the frames' bytes.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/evaluation.h"
#include "core/sequence.h"
#include "core/status.h"

namespace placerec::cli {

struct EvalInputs {
  std::vector<SequenceFrame> frames;
  std::string gt_file;               // empty when there is no ground truth
  std::string ignore_file;           // empty when nothing is ignored
  std::optional<GroundTruth> truth;  // set when gt_file is
};

// The sequence and its ground truth; `gt` and `ignore` default to
// gt_pairs.txt and ambiguous_pairs.txt beside the sequence, when present, so
// that a sequence folder evaluates with no flags. Pairs that name frames the
// sequence lacks are refused.
Result<EvalInputs> LoadEvalInputs(const std::string& sequence, const std::string& gt, const std::string& ignore);

// A frame's file, whole.
Result<std::vector<std::uint8_t>> ReadFrameBytes(const SequenceFrame& frame);

// `status` with the frame's index and path in front of its message.
Status FrameError(const SequenceFrame& frame, const Status& status);

}  // namespace placerec::cli
