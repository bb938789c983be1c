#include "core/sky_ground.h"

#include <cmath>
#include <deque>

namespace placerec {
namespace {

bool IsUniform(const Superpixel& node, const SkyGroundOptions& options) {
  return Uniformity(node.sift_count, node.area, options.alpha) > options.uniform_threshold;
}

// Grows `kind` from every seed already marked with it over similar
// neighbours (eq. 2), transitively: each superpixel selected brings in its
// own similar neighbours, as the paper's sentence reads.
void Grow(const SuperpixelGraph& graph, const SkyGroundOptions& options, BackgroundKind kind,
          std::vector<BackgroundKind>& labels) {
  std::deque<int> frontier;
  for (int v = 0; v < graph.size(); ++v) {
    if (labels[static_cast<std::size_t>(v)] == kind) frontier.push_back(v);
  }
  while (!frontier.empty()) {
    const int v = frontier.front();
    frontier.pop_front();
    const Hsv& colour = graph.nodes[static_cast<std::size_t>(v)].mean_colour;
    for (const Adjacency& a : graph.neighbors[static_cast<std::size_t>(v)]) {
      BackgroundKind& other = labels[static_cast<std::size_t>(a.node)];
      if (other != BackgroundKind::kNone) continue;
      const Hsv& neighbour = graph.nodes[static_cast<std::size_t>(a.node)].mean_colour;
      if (CylindricalDistance(colour, neighbour) < options.similar_distance) {
        other = kind;
        frontier.push_back(a.node);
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
  for (int v = 0; v < graph.size(); ++v) {
    const Superpixel& node = graph.nodes[static_cast<std::size_t>(v)];
    if (!IsUniform(node, options)) continue;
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
