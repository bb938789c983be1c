// The random-walk similarity test of Section II.A-B in two graph modes behind
// one interface: on the superpixel graph (default) or on the pixel lattice at a
// working resolution (Fig. 1(d) of the paper). Either way the answer is one
// probability per superpixel: how likely a walker from it first reaches the
// superpixel under test (label 1) rather than the known set V_k (label 2).
//
//   std::unique_ptr<RandomWalker> w = MakeRandomWalker(options, graph, segmentation, cylinder);
//   Result<std::vector<double>> p = w->SuperpixelProbabilities(seeds);  // seeds per superpixel
//
// Edge weights follow Grady [13]: w_ij = exp(-beta * d_ij^2), with d_ij the
// cylindrical HSV distance of eq. (2) between the two sides' colours.
// A RandomWalker keeps references to the graph and images it was made from,
// which must outlive it. Thread-compatible.
#pragma once

#include <memory>
#include <span>
#include <vector>

#include <opencv2/core.hpp>

#include "core/segmentation/dirichlet_solver.h"
#include "core/segmentation/superpixel_graph.h"
#include "core/segmentation/superpixels.h"
#include "core/status.h"

namespace placerec {

enum class RandomWalkGraphMode {
  kSuperpixelGraph,  // one node per superpixel (default: fast, ~0.3 ms a solve)
  kPixelLattice,     // one node per pixel of a working-resolution lattice, as in Fig. 1(d)
};

struct RandomWalkOptions {
  RandomWalkGraphMode mode = RandomWalkGraphMode::kSuperpixelGraph;  // the fast mode
  // Grady's beta in w = exp(-beta * D_cyl^2), D_cyl of eq. (2) in [0, sqrt(5)].
  double beta = 60.0;
  // Lower bound on an edge weight relative to the largest, so the system stays
  // well conditioned (Grady adds the same kind of epsilon).
  double min_relative_weight = 1e-6;
  // Superpixel mode: multiply each edge's weight by the length of the shared
  // boundary, so the superpixel graph is the pixel lattice with infinite
  // conductance inside each superpixel.
  bool weight_by_boundary = true;
  // Pixel-lattice mode: the longer side of the lattice in pixels.
  int lattice_max_side = 128;

  Status Validate() const;
};

class RandomWalker {
 public:
  virtual ~RandomWalker() = default;
  // seeds: one label per superpixel (size graph.size()). Returns one
  // probability of label 1 per superpixel (seeded ones: 1 or 0).
  virtual Result<std::vector<double>> SuperpixelProbabilities(std::span<const SeedLabel> seeds) = 0;
};

// segmentation and cylinder (BgrToCylinder, at the segmentation's resolution)
// are used by the pixel-lattice mode only; options must be valid.
std::unique_ptr<RandomWalker> MakeRandomWalker(const RandomWalkOptions& options,
                                               const SuperpixelGraph& graph,
                                               const SuperpixelSegmentation& segmentation,
                                               const cv::Mat& cylinder);

}  // namespace placerec
