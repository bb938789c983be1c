#include "core/segmentation/sky_ground.h"

#include <cmath>
#include <deque>
#include <utility>

namespace placerec {
namespace {

// A superpixel that may start the sky or ground: uniform by eq. (1) and
// large enough for eq. (1) to mean something.
bool IsUniformSeed(const Superpixel& node, double image_area, const SkyGroundOptions& options) {
  return node.area >= options.min_seed_area_fraction * image_area &&
         Uniformity(node.sift_count, node.area, options.alpha) > options.uniform_threshold;
}

// Grows `kind` from every seed already marked with it over neighbours
// similar to that seed by eq. (2), transitively. Each candidate is compared
// with the uniform seed it was reached from, not with the neighbour before
// it: a chain of small steps (the mixed-colour slivers along an object's
// edge) would otherwise walk from the ground into the object.
void Grow(const SuperpixelGraph& graph, const SkyGroundOptions& options, BackgroundKind kind,
          std::vector<BackgroundKind>& labels) {
  std::deque<std::pair<int, int>> frontier;  // (superpixel, the seed it was reached from)
  for (int v = 0; v < graph.size(); ++v) {
    if (labels[static_cast<std::size_t>(v)] == kind) frontier.emplace_back(v, v);
  }
  while (!frontier.empty()) {
    const auto [v, seed] = frontier.front();
    frontier.pop_front();
    const Hsv& seed_colour = graph.nodes[static_cast<std::size_t>(seed)].mean_colour;
    for (const Adjacency& a : graph.neighbors[static_cast<std::size_t>(v)]) {
      BackgroundKind& other = labels[static_cast<std::size_t>(a.node)];
      if (other != BackgroundKind::kNone) continue;
      const Hsv& neighbour = graph.nodes[static_cast<std::size_t>(a.node)].mean_colour;
      if (CylindricalDistance(seed_colour, neighbour) < options.similar_distance) {
        other = kind;
        frontier.emplace_back(a.node, seed);
      }
    }
  }
}

}  // namespace

Status SkyGroundOptions::Validate() const {
  if (alpha <= 0.0) return InvalidArgumentError("sky/ground alpha must be > 0");
  if (uniform_threshold <= 0.0 || uniform_threshold >= 1.0) {
    return InvalidArgumentError("uniform threshold must be in (0, 1)");
  }
  if (top_fraction < 0.0 || bottom_fraction < 0.0 || top_fraction + bottom_fraction > 1.0) {
    return InvalidArgumentError("top and bottom fractions must be >= 0 and sum to at most 1");
  }
  if (min_seed_area_fraction < 0.0 || min_seed_area_fraction > 1.0) {
    return InvalidArgumentError("min seed area fraction must be in [0, 1]");
  }
  if (similar_distance < 0.0) return InvalidArgumentError("similar distance must be >= 0");
  return Status::Ok();
}

double Uniformity(int sift_count, double area, double alpha) {
  if (area <= 0.0) return 0.0;
  return std::exp(-alpha * static_cast<double>(sift_count) / area);
}

SkyGround DetectSkyGround(const SuperpixelGraph& graph, const SkyGroundOptions& options) {
  SkyGround result;
  result.kind.assign(static_cast<std::size_t>(graph.size()), BackgroundKind::kNone);
  const double height = graph.image_size.height;
  const double image_area = static_cast<double>(graph.image_size.area());
  for (int v = 0; v < graph.size(); ++v) {
    const Superpixel& node = graph.nodes[static_cast<std::size_t>(v)];
    if (!IsUniformSeed(node, image_area, options)) continue;
    if (node.centroid.y < options.top_fraction * height) {
      result.kind[static_cast<std::size_t>(v)] = BackgroundKind::kSky;
    } else if (node.centroid.y > (1.0 - options.bottom_fraction) * height) {
      result.kind[static_cast<std::size_t>(v)] = BackgroundKind::kGround;
    }
  }
  // The sky grows first; a superpixel reached by both keeps the first label.
  Grow(graph, options, BackgroundKind::kSky, result.kind);
  Grow(graph, options, BackgroundKind::kGround, result.kind);
  for (BackgroundKind k : result.kind) {
    if (k == BackgroundKind::kSky) ++result.sky_count;
    if (k == BackgroundKind::kGround) ++result.ground_count;
  }
  return result;
}

}  // namespace placerec
