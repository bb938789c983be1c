#include "core/saliency.h"

#include <cmath>

namespace placerec {

Status SaliencyOptions::Validate() const {
  if (beta <= 0.0) return InvalidArgumentError("saliency beta must be > 0");
  if (threshold <= 0.0 || threshold >= 1.0) {
    return InvalidArgumentError("saliency threshold must be in (0, 1)");
  }
  if (min_sift < 1) return InvalidArgumentError("saliency min_sift must be >= 1");
  if (max_area_fraction <= 0.0 || max_area_fraction > 1.0) {
    return InvalidArgumentError("saliency max_area_fraction must be in (0, 1]");
  }
  return Status::Ok();
}

double Saliency(double area, int sift_count, double beta) {
  if (sift_count <= 0) return 0.0;
  return std::exp(-beta * area / static_cast<double>(sift_count));
}

std::vector<Region> MeasureRegions(const SuperpixelGraph& graph, const Grouping& grouping,
                                   const SaliencyOptions& options) {
  std::vector<Region> regions(static_cast<std::size_t>(grouping.region_count()));
  for (std::size_t r = 0; r < regions.size(); ++r) regions[r].kind = grouping.region_kind[r];
  for (int v = 0; v < graph.size(); ++v) {
    const Superpixel& node = graph.nodes[static_cast<std::size_t>(v)];
    Region& region = regions[static_cast<std::size_t>(grouping.region_of[static_cast<std::size_t>(v)])];
    region.superpixels.push_back(v);
    region.area += node.area;
    region.sift_count += node.sift_count;
    region.bbox = region.bbox.empty() ? node.bbox : (region.bbox | node.bbox);
  }
  const double image_area = static_cast<double>(graph.image_size.area());
  for (Region& region : regions) {
    if (region.kind != RegionKind::kObject) continue;
    region.saliency = Saliency(region.area, region.sift_count, options.beta);
    region.salient = region.saliency > options.threshold && region.sift_count >= options.min_sift &&
                     region.area <= options.max_area_fraction * image_area;
  }
  return regions;
}

}  // namespace placerec
