#include "core/segmentation/saliency.h"

#include <algorithm>
#include <cmath>
#include <numeric>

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
  if (!(target_share > 0.0 && target_share <= max_share && max_share <= 1.0)) {
    return InvalidArgumentError("saliency shares must satisfy 0 < target_share <= max_share <= 1");
  }
  if (min_objects < 0) return InvalidArgumentError("saliency min_objects must be >= 0");
  if (!(max_keypoint_share > 0.0 && max_keypoint_share <= 1.0)) {
    return InvalidArgumentError("saliency max_keypoint_share must be in (0, 1]");
  }
  return Status::Ok();
}

double Saliency(double area, int sift_count, double beta) {
  if (sift_count <= 0) return 0.0;
  return std::exp(-beta * area / static_cast<double>(sift_count));
}

namespace {

struct RegionSizes {
  std::vector<double> area;
  std::vector<int> keypoints;
};

RegionSizes SizesOf(const SuperpixelGraph& graph, const Grouping& grouping) {
  RegionSizes sizes{std::vector<double>(grouping.region_kind.size(), 0.0),
                    std::vector<int>(grouping.region_kind.size(), 0)};
  for (int v = 0; v < graph.size(); ++v) {
    const auto r = static_cast<std::size_t>(grouping.region_of[static_cast<std::size_t>(v)]);
    sizes.area[r] += graph.nodes[static_cast<std::size_t>(v)].area;
    sizes.keypoints[r] += graph.nodes[static_cast<std::size_t>(v)].sift_count;
  }
  return sizes;
}

// Gives every part of an oversized object region (over max_area, or over
// max_keypoints) a region of its own, part_of naming each superpixel's part;
// the emptied region ids are then compacted away.
void SplitOversized(const SuperpixelGraph& graph, double max_area, double max_keypoints,
                    const std::vector<int>& part_of, Grouping& grouping) {
  const RegionSizes sizes = SizesOf(graph, grouping);
  std::vector<int> region_of_part(static_cast<std::size_t>(graph.size()), -1);
  for (std::size_t v = 0; v < grouping.region_of.size(); ++v) {
    const std::size_t r = static_cast<std::size_t>(grouping.region_of[v]);
    const bool oversized = sizes.area[r] > max_area || sizes.keypoints[r] > max_keypoints;
    if (grouping.region_kind[r] != RegionKind::kObject || !oversized) continue;
    int& part_region = region_of_part[static_cast<std::size_t>(part_of[v])];
    if (part_region < 0) {
      part_region = grouping.region_count();
      grouping.region_kind.push_back(RegionKind::kObject);
    }
    grouping.region_of[v] = part_region;
  }
  std::vector<int> compact(grouping.region_kind.size(), -1);
  std::vector<RegionKind> kinds;
  for (int& r : grouping.region_of) {
    int& c = compact[static_cast<std::size_t>(r)];
    if (c < 0) {
      c = static_cast<int>(kinds.size());
      kinds.push_back(grouping.region_kind[static_cast<std::size_t>(r)]);
    }
    r = c;
  }
  grouping.region_kind = std::move(kinds);
}

// Criterion 1 and Section I's "certain number of features": the regions
// that may be salient at all.
bool Eligible(const Region& region, double image_area, const SaliencyOptions& options) {
  return region.kind == RegionKind::kObject && region.sift_count >= options.min_sift &&
         region.area <= options.max_area_fraction * image_area;
}

// The budget also holds criterion 1 in keypoints: a region that still holds
// more than max_keypoint_share of the frame's keypoints after the split is
// no object.
bool EligibleForBudget(const Region& region, int frame_keypoints, double image_area, const SaliencyOptions& options) {
  return Eligible(region, image_area, options) && region.sift_count <= options.max_keypoint_share * frame_keypoints;
}

// The frame's own threshold: the eligible regions in descending eq. (3)
// saliency fill the budget. Eq. (3) orders regions by keypoints per pixel
// for every beta, so they are ranked by that density directly (exp() of a
// sparse region underflows to equal zeros); ties keep the lower region id.
void SelectByBudget(std::vector<Region>& regions, int frame_keypoints, double image_area,
                    const SaliencyOptions& options) {
  std::vector<std::size_t> order;
  for (std::size_t r = 0; r < regions.size(); ++r) {
    if (EligibleForBudget(regions[r], frame_keypoints, image_area, options)) order.push_back(r);
  }
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return regions[a].sift_count * regions[b].area > regions[b].sift_count * regions[a].area;
  });
  const double total = std::max(frame_keypoints, 1);
  int kept = 0;
  int objects = 0;
  for (const std::size_t r : order) {
    if (kept >= options.target_share * total && objects >= options.min_objects) break;
    if (kept + regions[r].sift_count > options.max_share * total) continue;
    regions[r].salient = true;
    kept += regions[r].sift_count;
    ++objects;
  }
}

// The regions of the grouping as it stands, each judged salient or not.
std::vector<Region> JudgeRegions(const SuperpixelGraph& graph, const Grouping& grouping,
                                 const SaliencyOptions& options) {
  const double image_area = static_cast<double>(graph.image_size.area());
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
  int frame_keypoints = 0;
  for (Region& region : regions) {
    frame_keypoints += region.sift_count;
    if (region.kind != RegionKind::kObject) continue;
    region.saliency = Saliency(region.area, region.sift_count, options.beta);
    region.salient = options.selection == SaliencyOptions::Selection::kThreshold &&
                     region.saliency > options.threshold && Eligible(region, image_area, options);
  }
  if (options.selection == SaliencyOptions::Selection::kBudget) {
    SelectByBudget(regions, frame_keypoints, image_area, options);
  }
  return regions;
}

int SalientCount(const std::vector<Region>& regions) {
  return static_cast<int>(std::count_if(regions.begin(), regions.end(), [](const Region& r) { return r.salient; }));
}

}  // namespace

std::vector<Region> MeasureRegions(const SuperpixelGraph& graph, Grouping& grouping,
                                   const SaliencyOptions& options) {
  if (!options.split_oversized) return JudgeRegions(graph, grouping, options);
  const double max_area = options.max_area_fraction * static_cast<double>(graph.image_size.area());
  const double max_keypoints = options.max_keypoint_share * static_cast<double>(graph.keypoint_node.size());
  SplitOversized(graph, max_area, max_keypoints, grouping.piece_of, grouping);
  std::vector<Region> regions = JudgeRegions(graph, grouping, options);
  const bool too_few = options.selection == SaliencyOptions::Selection::kBudget &&
                       SalientCount(regions) < options.min_objects;
  if (!options.split_pieces || !too_few) return regions;
  std::vector<int> superpixel(static_cast<std::size_t>(graph.size()));
  std::iota(superpixel.begin(), superpixel.end(), 0);  // each superpixel a part of its own
  SplitOversized(graph, max_area, max_keypoints, superpixel, grouping);
  return JudgeRegions(graph, grouping, options);
}

}  // namespace placerec
