// The sequence format of the shared data (../shared/data/README.md): the
// frames of a run in capture order, and the frame pairs that are, or are
// ambiguously, the same place.
//
//   Result<std::vector<SequenceFrame>> frames = ReadSequence(dir + "/sequence.txt");
//   Result<PairSet> gt = ReadPairs(dir + "/gt_pairs.txt");
//
// sequence.txt: `index path robot_id t_seconds` per line; pair files: `i j`.
// In both, lines whose first non-blank character is `#` are comments and
// blank lines are skipped. Any other line that does not parse is an
// InvalidArgument naming the line ("line 7: ..."; the file readers prefix the
// file name), never a silent skip: a typo in ground truth would otherwise
// change every figure computed from it. The Parse* functions take untrusted
// text and never crash on it. Thread-safe (pure functions).
#pragma once

#include <set>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "core/place_types.h"
#include "core/status.h"

namespace placerec {

struct SequenceFrame {
  int index = 0;     // the frame's number in the sequence (what pair files refer to)
  std::string path;  // the image, resolved against the sequence file's folder
  RobotId robot;     // who took it
  double time = 0.0; // seconds, finite
};

// Frame pairs, each stored as (smaller index, larger index).
using PairSet = std::set<std::pair<int, int>>;

// Parses sequence.txt text; relative paths are joined to base_dir (kept as
// they are when base_dir is empty). Frames come back in line order. Rejects
// a wrong field count, a negative or non-numeric index, a non-numeric or
// non-finite time, a duplicate index and an empty robot.
Result<std::vector<SequenceFrame>> ParseSequence(std::string_view text, const std::string& base_dir);

// Parses gt_pairs.txt / ambiguous_pairs.txt text. Rejects a wrong field
// count, negative or non-numeric indices and a frame paired with itself;
// a pair listed twice (in either order) is kept once.
Result<PairSet> ParsePairs(std::string_view text);

// The file readers: NotFound when the file cannot be read, else the parse
// result with the file name in front of any error message.
Result<std::vector<SequenceFrame>> ReadSequence(const std::string& file);
Result<PairSet> ReadPairs(const std::string& file);

}  // namespace placerec
