// The jigsaw-puzzle grouping of Section II.B: with sky and ground known, test
// each large superpixel against its known surroundings by random walks, keep
// the ones that look different from everything around them as objects, merge
// the undecided pairs that both agree, then give each small superpixel to its
// most similar large neighbour or make it a small object of its own.
//
//   Result<Grouping> g = GroupSuperpixels(graph, sky_ground, *walker, options);
//   int region = g->region_of[superpixel];
//
// Thread-compatible (the walker is used, not shared).
#pragma once

#include <cstdint>
#include <vector>

#include "core/scene.h"
#include "core/segmentation/random_walker.h"
#include "core/segmentation/sky_ground.h"
#include "core/segmentation/superpixel_graph.h"
#include "core/status.h"

namespace placerec {

struct JigsawOptions {
  // V_uk,b: "the first m large superpixels ... account for more than 70% of
  // the total size of all the superpixels in V_uk".
  double large_area_fraction = 0.70;
  // A similarity probability above this is "high", at or below "low". 0.5 is
  // the random walker's own decision rule: a node belongs to the label its
  // walker most likely reaches first [13].
  double high_probability = 0.5;
  // A small superpixel that no tested large superpixel recorded a probability
  // on (all its neighbours are small or background) joins its most similar
  // neighbouring object when closer than this by eq. (2), else stands alone.
  double small_similar_distance = 0.08;

  Status Validate() const;
};

struct Grouping {
  std::vector<int> region_of;           // per superpixel: its region
  std::vector<RegionKind> region_kind;  // per region
  // Per superpixel: the large superpixel whose piece of the puzzle it is
  // (itself when large, sky, ground or a small object of its own).
  std::vector<int> piece_of;
  // Per superpixel: 0 not large, 1 large and decided directly, 2 large and undecided.
  std::vector<std::uint8_t> large_decision;
  JigsawStats stats;

  int region_count() const { return static_cast<int>(region_kind.size()); }
};

// The split of V_uk into V_uk,b and V_uk,s: of `candidates` (superpixel
// indices), the first m by descending area whose total is more than
// `fraction` of all the candidates' area. Ties keep the candidates' order.
std::vector<int> SelectLarge(const SuperpixelGraph& graph, std::vector<int> candidates,
                             double fraction);

// walker must have been made for `graph`. Fails only if a solve fails.
Result<Grouping> GroupSuperpixels(const SuperpixelGraph& graph, const SkyGround& sky_ground,
                                  RandomWalker& walker, const JigsawOptions& options);

}  // namespace placerec
