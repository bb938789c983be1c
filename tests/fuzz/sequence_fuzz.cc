// The sequence and pair file parsers (core/sequence.h) on any text: no
// crash, and what parses holds what the format promises.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <set>
#include <string_view>

#include "core/sequence.h"
#include "tests/fuzz/fuzz_check.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using placerec::fuzz::Check;
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const placerec::Result<std::vector<placerec::SequenceFrame>> frames = placerec::ParseSequence(text, "base");
  if (frames.ok()) {
    std::set<int> indices;
    for (const placerec::SequenceFrame& frame : *frames) {
      Check(frame.index >= 0, "frame index >= 0");
      Check(indices.insert(frame.index).second, "frame indices are distinct");
      Check(std::isfinite(frame.time), "frame time is finite");
      Check(!frame.robot.value.empty(), "frame robot is not empty");
      Check(!frame.path.empty(), "frame path is not empty");
    }
  } else {
    Check(frames.status().message().rfind("line ", 0) == 0, "a sequence error names its line");
  }
  const placerec::Result<placerec::PairSet> pairs = placerec::ParsePairs(text);
  if (pairs.ok()) {
    for (const auto& [first, second] : *pairs) Check(0 <= first && first < second, "pairs are (smaller, larger)");
  } else {
    Check(pairs.status().message().rfind("line ", 0) == 0, "a pair error names its line");
  }
  return 0;
}
