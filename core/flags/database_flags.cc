#include "core/flags/database_flags.h"

namespace placerec::cli {

void DatabaseFlags::Register(CLI::App& command) {
  PlaceDatabaseOptions& o = options;
  command.add_option("--min-gap", o.min_time_gap_s,
                     "seconds between a robot's own frames for a loop, in the database and in scoring")
      ->capture_default_str();
  command.add_option("--ratio", o.matching.ratio, "Lowe's ratio test")->capture_default_str();
  command.add_option("--max-distance", o.matching.max_distance,
                     "largest descriptor distance of a correspondence (0: none)")
      ->capture_default_str();
  command.add_flag("--mutual", o.matching.mutual, "mutual nearest neighbours only");
  command.add_option("--min-correspondences", o.matching.min_correspondences,
                     "fewest correspondences for two objects to match")
      ->capture_default_str();
  command.add_option("--min-object-fraction", o.matching.min_fraction,
                     "fewest correspondences as a fraction of the smaller object")
      ->capture_default_str();
  command.add_option("--recent-frames", o.recent_frames,
                     "a robot's recent frames an index object must be re-observed in")
      ->capture_default_str();
  command.add_option("--min-matched-fraction", o.min_matched_fraction,
                     "step 5: fraction of O_c matched in O_m for a loop")
      ->capture_default_str();
  command.add_option("--min-count-ratio", o.min_object_count_ratio,
                     "step 5: min(|O_c|,|O_m|)/max(|O_c|,|O_m|) at least this")
      ->capture_default_str();
  command.add_option("--max-candidates", o.max_candidates, "step 5: candidate scenes compared per frame")
      ->capture_default_str();
  command.add_option("--count-window", o.index.count_window,
                     "range-tree window: +-this fraction of the SIFT count")
      ->capture_default_str();
  command.add_flag("--exhaustive", o.index.exhaustive,
                   "verify every landmark of the count window (no sketch filter)");
  command.add_option("--sketch-search", sketch_search,
                     "the search inside the count window: scan (every sketch) or buckets (LSH bands of the sketch)")
      ->check(CLI::IsMember({"scan", "buckets"}));
  command.add_option("--band-rows", o.index.band_rows, "sketch entries a band of the bucket search (1 to 4)")
      ->capture_default_str();
  command.add_option("--band-sketches", o.index.band_sketches,
                     "MinHash sketches of 32 entries the bucket search's bands are cut from")
      ->capture_default_str();
  command.add_flag("--probe-all,!--probe-index-only", o.probe_with_all_objects,
                   "search the range tree with every salient object, not only the index objects");
  command.add_flag("--geometry,!--no-geometry", o.geometry.enabled,
                   "confirm loops with a RANSAC geometric model");
  command.add_option("--geometry-model", geometry_model,
                     "the geometric check's model: homography (default) or fundamental")
      ->check(CLI::IsMember({"homography", "fundamental"}));
  command.add_option("--min-inliers", o.geometry.min_inliers, "geometric check: fewest RANSAC inliers")
      ->capture_default_str();
  command.add_option("--frame-exact-below", o.frame_cells.exact_below,
                     "step 5: frames with fewer keypoints are matched exhaustively, larger ones through cells")
      ->capture_default_str();
  command.add_option("--frame-cell-rows", o.frame_cells.rows_per_cell,
                     "step 5: the frame's keypoints per cell (k-means cells of its descriptors)")
      ->capture_default_str();
  command.add_option("--frame-probe-share", o.frame_cells.probe_share,
                     "step 5: share of the frame's cells each stored descriptor searches")
      ->capture_default_str();
  command.add_option("--frame-max-distance", o.frame_matching.max_distance,
                     "step 5: largest descriptor distance of a correspondence with the whole frame (0: none)")
      ->capture_default_str();
  command.add_option("--min-score", o.geometry.min_score,
                     "a loop stands when its score (inliers / stored descriptors of m, raised by temporal support) "
                     "is at least this")
      ->capture_default_str();
  command.add_flag("--temporal,!--no-temporal", o.temporal.enabled,
                   "temporal consistency: a loop next to the previous frame's loop is supported");
  command.add_option("--temporal-window", o.temporal.window, "temporal support: scenes either side of m")
      ->capture_default_str();
  command.add_option("--temporal-history", o.temporal.history,
                     "temporal support: the robot's last frames whose loops count")
      ->capture_default_str();
  command.add_option("--min-support-inliers", o.temporal.min_support_inliers,
                     "temporal support: fewest RANSAC inliers of an unreported loop kept as support")
      ->capture_default_str();
  command.add_option("--temporal-carry", o.temporal.carry,
                     "temporal support: a loop k frames back gives carry^(k-1) of its score; with --temporal-support "
                     "added, the share of the support a loop's score adds")
      ->capture_default_str();
  command.add_option("--temporal-support", temporal_support,
                     "temporal support: scaled (a loop's own score times 1 + gain x support, default) or added "
                     "(its own score plus carry x support)")
      ->check(CLI::IsMember({"scaled", "added"}));
  command.add_option("--temporal-gain", o.temporal.gain, "temporal support: the gain of --temporal-support scaled")
      ->capture_default_str();
  command.add_flag("--temporal-continuity,!--no-temporal-continuity", o.temporal.require_continuity,
                   "temporal support: only from a previous loop onto a scene that the current frame's own comparison "
                   "confirms (passes the geometric check)");
  command.add_flag("--rehearsal,!--no-rehearsal", o.rehearsal.enabled,
                   "a frame that overlaps one of its robot's newest scenes closely strengthens that scene instead "
                   "of being stored");
  command.add_option("--rehearsal-recent", o.rehearsal.recent,
                     "rehearsal: the robot's newest stored scenes a frame may be rehearsed into")
      ->capture_default_str();
  command.add_option("--rehearsal-min-overlap", o.rehearsal.min_overlap,
                     "rehearsal: fewest correspondences with the scene, as a share of the larger one's stored "
                     "descriptors")
      ->capture_default_str();
  command.add_option("--max-scenes", o.retention.max_scenes,
                     "retention: stored scenes at most; past it the lightest of the least recently matched are "
                     "evicted (0: no limit)")
      ->capture_default_str();
  command.add_option("--max-index-bytes", o.retention.max_index_bytes,
                     "retention: bytes of in-memory index at most, e.g. 8GB (0: no limit)")
      ->transform(CLI::AsSizeValue(false))
      ->capture_default_str();
  command.add_option("--retention-pool", o.retention.pool,
                     "retention: the least recently matched scenes among which the lightest is evicted first")
      ->capture_default_str();
  command.add_option("--retention-slack", o.retention.slack,
                     "retention: past a limit, evict down to this share below it (batches of evictions)")
      ->capture_default_str();
  command.add_option("--loop-protection", o.retention.loop_protection_s,
                     "retention: seconds of capture time for which a loop spares both its scenes while others can go")
      ->capture_default_str();
  command.add_flag("--retention-thinning,!--no-retention-thinning", o.retention.prefer_redundant,
                   "retention: among the lightest, evict first a scene whose landmarks other scenes hold too");
}

Status DatabaseFlags::Resolve() {
  options.geometry.model = geometry_model == "fundamental" ? GeometricCheckOptions::Model::kFundamental
                                                           : GeometricCheckOptions::Model::kHomography;
  options.index.search = sketch_search == "scan" ? SketchSearch::kScan : SketchSearch::kBuckets;
  options.temporal.combination = temporal_support == "added" ? TemporalOptions::Combination::kAdded
                                                             : TemporalOptions::Combination::kScaled;
  return options.Validate();
}

}  // namespace placerec::cli
