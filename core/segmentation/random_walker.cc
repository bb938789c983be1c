#include "core/segmentation/random_walker.h"

#include <algorithm>
#include <cmath>
#include <exception>
#include <limits>
#include <new>
#include <string>
#include <utility>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "core/segmentation/color.h"

namespace placerec {

Status RandomWalkOptions::Validate() const {
  if (!(beta > 0.0) || !std::isfinite(beta)) return InvalidArgumentError("beta must be > 0");
  if (!(min_relative_weight > 0.0 && min_relative_weight < 1.0)) {
    return InvalidArgumentError("min_relative_weight must be in (0, 1)");
  }
  if (lattice_max_side < 8) return InvalidArgumentError("lattice_max_side must be >= 8");
  if (mode != RandomWalkGraphMode::kSuperpixelGraph && mode != RandomWalkGraphMode::kPixelLattice) {
    return InvalidArgumentError("unknown random walk graph mode");
  }
  return Status::Ok();
}

namespace {

// Runs body, turning the exceptions OpenCV and Eigen may throw into a Status:
// errors cross module boundaries as Status (core/status.h), never as throws.
template <typename F>
auto Guarded(F&& body) -> decltype(body()) {
  try {
    return body();
  } catch (const cv::Exception& e) {
    return InternalError(std::string("OpenCV failed in the random walker: ") + e.what());
  } catch (const std::bad_alloc&) {
    return ResourceExhaustedError("out of memory in the random walker");
  } catch (const std::exception& e) {
    return InternalError(std::string("random walker failed: ") + e.what());
  }
}

// Sets each edge's weight from its log-conductance log_weights[e]. Grady's
// potentials do not change when every weight is scaled alike, so weights are
// taken relative to the largest (computed in the log domain: exp(-beta d^2)
// alone underflows for large beta) and floored at min_relative, Grady's
// epsilon that keeps L_U well conditioned and every edge strictly positive.
void SetRelativeWeights(const std::vector<double>& log_weights, double min_relative,
                        std::vector<WeightedEdge>& edges) {
  double max_log = -std::numeric_limits<double>::infinity();
  for (const double w : log_weights) max_log = std::max(max_log, w);
  for (std::size_t e = 0; e < edges.size(); ++e) {
    const double relative = std::isfinite(max_log) ? std::exp(log_weights[e] - max_log) : 1.0;
    edges[e].weight = std::max(relative, min_relative);
  }
}

// Grady's Gaussian weighting w = exp(-beta * d^2), as a log.
double LogConductance(double beta, double squared_distance) { return -beta * squared_distance; }

Status ValidateSeeds(std::span<const SeedLabel> seeds, int superpixel_count) {
  if (seeds.size() != static_cast<std::size_t>(superpixel_count)) {
    return InvalidArgumentError("seeds.size() " + std::to_string(seeds.size()) +
                                " != superpixel count " + std::to_string(superpixel_count));
  }
  const auto has = [&](SeedLabel label) {
    return std::find(seeds.begin(), seeds.end(), label) != seeds.end();
  };
  if (!has(SeedLabel::kForeground)) return InvalidArgumentError("no foreground seed");
  if (!has(SeedLabel::kBackground)) return InvalidArgumentError("no background seed");
  return Status::Ok();
}

// The seeded superpixels' own probabilities are exactly 1 or 0 whatever a
// graph's approximation made of them.
void PinSeeds(std::span<const SeedLabel> seeds, std::vector<double>& probabilities) {
  for (std::size_t i = 0; i < seeds.size(); ++i) {
    if (seeds[i] == SeedLabel::kForeground) probabilities[i] = 1.0;
    if (seeds[i] == SeedLabel::kBackground) probabilities[i] = 0.0;
  }
}

// ---------------------------------------------------------------------------
// Superpixel-graph mode: Section II.B's G = (V, E) itself is the walker's graph.

Result<WeightedGraph> SuperpixelWeightedGraph(const RandomWalkOptions& options,
                                              const SuperpixelGraph& graph) {
  if (graph.neighbors.size() != graph.nodes.size()) {
    return InvalidArgumentError("superpixel graph has " + std::to_string(graph.neighbors.size()) +
                                " adjacency lists for " + std::to_string(graph.size()) + " nodes");
  }
  WeightedGraph weighted{.node_count = graph.size(), .edges = {}};
  std::vector<double> log_weights;
  for (int i = 0; i < graph.size(); ++i) {
    for (const Adjacency& adjacency : graph.neighbors[i]) {
      if (adjacency.node < 0 || adjacency.node >= graph.size()) {
        return InvalidArgumentError("superpixel graph edge to node " +
                                    std::to_string(adjacency.node) + " out of range");
      }
      // Lists are symmetric: keep each pair once, from its lower end.
      if (adjacency.node <= i) continue;
      // Eq. (2) between the two superpixels' mean colours.
      const double d = CylindricalDistance(graph.nodes[i].mean_colour,
                                           graph.nodes[adjacency.node].mean_colour);
      double log_weight = LogConductance(options.beta, d * d);
      // A superpixel is a region of infinite internal conductance; the
      // lattice edges across a shared boundary act in parallel, so their
      // conductances add up to boundary_length times one edge's.
      if (options.weight_by_boundary) {
        log_weight = adjacency.boundary_length > 0
                         ? log_weight + std::log(static_cast<double>(adjacency.boundary_length))
                         : -std::numeric_limits<double>::infinity();
      }
      weighted.edges.push_back({i, adjacency.node, 0.0});
      log_weights.push_back(log_weight);
    }
  }
  SetRelativeWeights(log_weights, options.min_relative_weight, weighted.edges);
  return weighted;
}

class SuperpixelGraphWalker final : public RandomWalker {
 public:
  SuperpixelGraphWalker(const RandomWalkOptions& options, const SuperpixelGraph& graph)
      : superpixel_count_(graph.size()) {
    init_status_ = Guarded([&]() -> Status {
      if (Status status = options.Validate(); !status.ok()) return status;
      Result<WeightedGraph> weighted = SuperpixelWeightedGraph(options, graph);
      if (!weighted.ok()) return weighted.status();
      weighted_ = std::move(weighted).value();
      return Status::Ok();
    });
  }

  Result<std::vector<double>> SuperpixelProbabilities(std::span<const SeedLabel> seeds) override {
    if (!init_status_.ok()) return init_status_;
    if (Status status = ValidateSeeds(seeds, superpixel_count_); !status.ok()) return status;
    return Guarded([&] { return SolveRandomWalk(weighted_, seeds); });
  }

 private:
  int superpixel_count_;
  Status init_status_;  // why the graph could not be built, returned by every call
  WeightedGraph weighted_;
};

// ---------------------------------------------------------------------------
// Pixel-lattice mode: Grady's original 4-connected pixel graph (Fig. 1(d)), at
// a working resolution, with seeds painted over whole superpixels.

// Longer side lattice_max_side, aspect kept, never larger than the input.
cv::Size LatticeSize(cv::Size input, int max_side) {
  const int longer = std::max(input.width, input.height);
  if (longer <= max_side) return input;
  const double scale = static_cast<double>(max_side) / longer;
  return cv::Size(std::max(1, static_cast<int>(std::lround(input.width * scale))),
                  std::max(1, static_cast<int>(std::lround(input.height * scale))));
}

Status ValidateLatticeInputs(const SuperpixelGraph& graph,
                             const SuperpixelSegmentation& segmentation, const cv::Mat& cylinder) {
  const cv::Mat& labels = segmentation.labels;
  if (labels.empty() || labels.type() != CV_32SC1) {
    return InvalidArgumentError("pixel lattice needs CV_32S superpixel labels");
  }
  if (cylinder.type() != CV_32FC3 || cylinder.size() != labels.size()) {
    return InvalidArgumentError("pixel lattice needs a CV_32FC3 cylinder image of the labels' size");
  }
  if (segmentation.count != graph.size()) {
    return InvalidArgumentError("segmentation has " + std::to_string(segmentation.count) +
                                " superpixels, the graph " + std::to_string(graph.size()));
  }
  if (graph.image_size.width <= 0 || graph.image_size.height <= 0) {
    return InvalidArgumentError("superpixel graph has an empty image size");
  }
  double min_label = 0.0;
  double max_label = 0.0;
  cv::minMaxIdx(labels, &min_label, &max_label);
  if (min_label < 0 || max_label >= segmentation.count) {
    return InvalidArgumentError("superpixel label out of [0, count)");
  }
  return Status::Ok();
}

// The 4-neighbour lattice with Grady's weights on eq. (2)'s distance, which is
// Euclidean in cylinder coordinates.
WeightedGraph LatticeGraph(const cv::Mat& cylinder, const RandomWalkOptions& options) {
  const int width = cylinder.cols;
  const int height = cylinder.rows;
  WeightedGraph lattice{.node_count = width * height, .edges = {}};
  const std::size_t edge_count = static_cast<std::size_t>((width - 1) * height + width * (height - 1));
  lattice.edges.reserve(edge_count);
  std::vector<double> log_weights;
  log_weights.reserve(edge_count);
  const auto add_edge = [&](int p, int q, const cv::Vec3f& cp, const cv::Vec3f& cq) {
    const cv::Vec3d diff = cv::Vec3d(cp) - cv::Vec3d(cq);
    lattice.edges.push_back({p, q, 0.0});
    log_weights.push_back(LogConductance(options.beta, diff.dot(diff)));
  };
  for (int y = 0; y < height; ++y) {
    const cv::Vec3f* row = cylinder.ptr<cv::Vec3f>(y);
    const cv::Vec3f* next_row = y + 1 < height ? cylinder.ptr<cv::Vec3f>(y + 1) : nullptr;
    for (int x = 0; x < width; ++x) {
      const int p = y * width + x;
      if (x + 1 < width) add_edge(p, p + 1, row[x], row[x + 1]);
      if (next_row != nullptr) add_edge(p, p + width, row[x], next_row[x]);
    }
  }
  SetRelativeWeights(log_weights, options.min_relative_weight, lattice.edges);
  return lattice;
}

class PixelLatticeWalker final : public RandomWalker {
 public:
  PixelLatticeWalker(const RandomWalkOptions& options, const SuperpixelGraph& graph,
                     const SuperpixelSegmentation& segmentation, const cv::Mat& cylinder)
      : superpixel_count_(graph.size()) {
    init_status_ = Guarded([&] { return Build(options, graph, segmentation, cylinder); });
  }

  Result<std::vector<double>> SuperpixelProbabilities(std::span<const SeedLabel> seeds) override {
    if (!init_status_.ok()) return init_status_;
    if (Status status = ValidateSeeds(seeds, superpixel_count_); !status.ok()) return status;
    return Guarded([&] { return Solve(seeds); });
  }

 private:
  Status Build(const RandomWalkOptions& options, const SuperpixelGraph& graph,
               const SuperpixelSegmentation& segmentation, const cv::Mat& cylinder) {
    if (Status status = options.Validate(); !status.ok()) return status;
    if (Status status = ValidateLatticeInputs(graph, segmentation, cylinder); !status.ok()) {
      return status;
    }
    const cv::Size size = LatticeSize(segmentation.labels.size(), options.lattice_max_side);
    cv::Mat lattice_cylinder;
    if (size == cylinder.size()) {
      lattice_cylinder = cylinder;
      labels_ = segmentation.labels.clone();
    } else {
      // Area averaging keeps each lattice pixel's colour the mean of the
      // pixels it covers; labels must not be blended, so nearest.
      cv::resize(cylinder, lattice_cylinder, size, 0, 0, cv::INTER_AREA);
      cv::resize(segmentation.labels, labels_, size, 0, 0, cv::INTER_NEAREST);
    }
    lattice_ = LatticeGraph(lattice_cylinder, options);
    CountLatticePixels();
    MapCentroids(graph);
    return Status::Ok();
  }

  void CountLatticePixels() {
    pixel_count_.assign(static_cast<std::size_t>(superpixel_count_), 0);
    for (int y = 0; y < labels_.rows; ++y) {
      const int* row = labels_.ptr<int>(y);
      for (int x = 0; x < labels_.cols; ++x) ++pixel_count_[row[x]];
    }
  }

  // A superpixel too small to own a lattice pixel is represented by the
  // lattice pixel under its centroid (full-resolution coordinates, pixel x
  // covering [x, x + 1)).
  void MapCentroids(const SuperpixelGraph& graph) {
    centroid_pixel_.assign(static_cast<std::size_t>(superpixel_count_), 0);
    const double sx = static_cast<double>(labels_.cols) / graph.image_size.width;
    const double sy = static_cast<double>(labels_.rows) / graph.image_size.height;
    for (int i = 0; i < superpixel_count_; ++i) {
      const cv::Point2d& c = graph.nodes[i].centroid;
      const int x = std::clamp(static_cast<int>(std::floor(c.x * sx)), 0, labels_.cols - 1);
      const int y = std::clamp(static_cast<int>(std::floor(c.y * sy)), 0, labels_.rows - 1);
      centroid_pixel_[i] = y * labels_.cols + x;
    }
  }

  // Every lattice pixel of a seeded superpixel carries its seed (the paper
  // seeds whole superpixels). A seeded superpixel without lattice pixels
  // seeds its centroid pixel, unless a visible seeded superpixel owns it.
  std::vector<SeedLabel> LatticeSeeds(std::span<const SeedLabel> seeds) const {
    std::vector<SeedLabel> lattice_seeds(static_cast<std::size_t>(lattice_.node_count));
    for (int y = 0; y < labels_.rows; ++y) {
      const int* row = labels_.ptr<int>(y);
      for (int x = 0; x < labels_.cols; ++x) lattice_seeds[y * labels_.cols + x] = seeds[row[x]];
    }
    for (int i = 0; i < superpixel_count_; ++i) {
      SeedLabel& pixel = lattice_seeds[centroid_pixel_[i]];
      if (pixel_count_[i] == 0 && pixel == SeedLabel::kUnseeded) pixel = seeds[i];
    }
    return lattice_seeds;
  }

  Result<std::vector<double>> Solve(std::span<const SeedLabel> seeds) const {
    Result<std::vector<double>> pixels = SolveRandomWalk(lattice_, LatticeSeeds(seeds));
    if (!pixels.ok()) {
      return Status(pixels.status().code(),
                    "pixel lattice " + std::to_string(labels_.cols) + "x" +
                        std::to_string(labels_.rows) + ": " + pixels.status().message());
    }
    // A superpixel's probability is the mean over its lattice pixels.
    std::vector<double> probabilities(static_cast<std::size_t>(superpixel_count_), 0.0);
    for (int y = 0; y < labels_.rows; ++y) {
      const int* row = labels_.ptr<int>(y);
      for (int x = 0; x < labels_.cols; ++x) probabilities[row[x]] += (*pixels)[y * labels_.cols + x];
    }
    for (int i = 0; i < superpixel_count_; ++i) {
      probabilities[i] = pixel_count_[i] > 0 ? probabilities[i] / pixel_count_[i]
                                             : (*pixels)[centroid_pixel_[i]];
    }
    PinSeeds(seeds, probabilities);
    return probabilities;
  }

  int superpixel_count_;
  Status init_status_;            // why the lattice could not be built, returned by every call
  cv::Mat labels_;                // CV_32S superpixel label per lattice pixel
  WeightedGraph lattice_;         // node y * labels_.cols + x
  std::vector<int> pixel_count_;  // lattice pixels per superpixel
  std::vector<int> centroid_pixel_;  // lattice node under each superpixel's centroid
};

}  // namespace

std::unique_ptr<RandomWalker> MakeRandomWalker(const RandomWalkOptions& options,
                                               const SuperpixelGraph& graph,
                                               const SuperpixelSegmentation& segmentation,
                                               const cv::Mat& cylinder) {
  if (options.mode == RandomWalkGraphMode::kPixelLattice) {
    return std::make_unique<PixelLatticeWalker>(options, graph, segmentation, cylinder);
  }
  return std::make_unique<SuperpixelGraphWalker>(options, graph);
}

}  // namespace placerec
