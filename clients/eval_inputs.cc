#include "clients/eval_inputs.h"

#include <filesystem>
#include <fstream>
#include <iterator>

namespace placerec::cli {
namespace {

// `name` beside the sequence file, or "" when there is none.
std::string Beside(const std::string& sequence, const char* name) {
  const std::filesystem::path path = std::filesystem::path(sequence).parent_path() / name;
  std::error_code ec;
  return std::filesystem::is_regular_file(path, ec) ? path.string() : std::string();
}

Result<PairSet> LoadPairs(const std::string& file, const std::vector<SequenceFrame>& frames) {
  Result<PairSet> pairs = ReadPairs(file);
  if (!pairs.ok()) return pairs.status();
  if (Status s = CheckPairsInSequence(*pairs, frames); !s.ok()) {
    return InvalidArgumentError(file + ": " + s.message());
  }
  return pairs;
}

}  // namespace

Result<EvalInputs> LoadEvalInputs(const std::string& sequence, const std::string& gt, const std::string& ignore) {
  EvalInputs in;
  Result<std::vector<SequenceFrame>> frames = ReadSequence(sequence);
  if (!frames.ok()) return frames.status();
  if (frames->empty()) return InvalidArgumentError(sequence + ": no frames");
  in.frames = std::move(*frames);
  in.gt_file = gt.empty() ? Beside(sequence, "gt_pairs.txt") : gt;
  in.ignore_file = ignore.empty() ? Beside(sequence, "ambiguous_pairs.txt") : ignore;
  GroundTruth truth;
  if (!in.ignore_file.empty()) {
    Result<PairSet> ignored = LoadPairs(in.ignore_file, in.frames);
    if (!ignored.ok()) return ignored.status();
    truth.ignored = std::move(*ignored);
  }
  if (!in.gt_file.empty()) {
    Result<PairSet> loops = LoadPairs(in.gt_file, in.frames);
    if (!loops.ok()) return loops.status();
    truth.loops = std::move(*loops);
    in.truth = std::move(truth);
  }
  return in;
}

Result<std::vector<std::uint8_t>> ReadFrameBytes(const SequenceFrame& frame) {
  std::ifstream in(frame.path, std::ios::binary);
  std::vector<std::uint8_t> bytes;
  if (in) bytes.assign(std::istreambuf_iterator<char>(in), {});
  if (!in && !in.eof()) {
    return NotFoundError("frame " + std::to_string(frame.index) + ": cannot read " + frame.path);
  }
  return bytes;
}

Status FrameError(const SequenceFrame& frame, const Status& status) {
  return Status(status.code(),
                "frame " + std::to_string(frame.index) + " (" + frame.path + "): " + status.message());
}

}  // namespace placerec::cli
