#include "tests/bench/scale/ours_run.h"

#include <algorithm>
#include <cstdio>
#include <map>
#include <memory>
#include <optional>
#include <string>

#include "core/places/landmark_index.h"
#include "core/places/object_matcher.h"
#include "core/places/place_database.h"
#include "tests/bench/bench_support.h"
#include "tests/bench/scale/interleaved.h"
#include "tests/bench/scale/mapped_descriptors.h"
#include "tests/bench/scale/process_memory.h"

namespace placerec::bench::scale {
namespace {

Measure QueryOurs(const PlaceDatabase& db, const QuerySet& q, int photos) {
  return Interleaved(q, photos, [&](int kind, std::size_t k) {
    const SceneDescription& d = kind == 0 ? q.matched[k] : kind == 1 ? q.corridor[k] : q.shuffled[k];
    return db.Query(d, kMaxResults);
  });
}

// What PlaceDatabase::Query does before step 5, replayed on a shadow
// LandmarkIndex filled with the same landmarks in the same order (the
// database's own index is private): the sketch shortlist plus the ratio-test
// verification of every query object, and the number of scenes voted for.
//
// The verification share is estimated from outside: for each query object,
// one ObjectCorrespondences of the object against itself (the landmarks it
// is verified against have a similar count: the same SIFT-count window),
// timed, times the number of landmarks FindBest verified for it.
ProbeBreakdown Breakdown(const LandmarkIndex& shadow, const PlaceDatabaseOptions& options,
                         const std::vector<SceneDescription>& queries) {
  ProbeBreakdown row;
  std::vector<double> to_stored, probes, verify;
  double candidates = 0;
  const LandmarkIndex::ProbeCounts before = shadow.probe_counts();
  for (const SceneDescription& d : queries) {
    const auto a = Clock::now();
    const StoredScene c = ToStoredScene(d, RobotId{}, 0.0);
    const auto b = Clock::now();
    std::map<SceneId, int> votes;
    std::vector<long> verified;
    for (const StoredObject& object : c.objects) {
      const long v0 = shadow.probe_counts().verified;
      const std::optional<LandmarkMatch> match = shadow.FindBest(object, options.matching);
      verified.push_back(shadow.probe_counts().verified - v0);
      if (!match) continue;
      for (const SceneId s : shadow.ScenesOf(match->id)) ++votes[s];
    }
    const auto e = Clock::now();
    to_stored.push_back(Ms(a, b));
    probes.push_back(Ms(b, e));
    candidates += static_cast<double>(votes.size());
    double verify_ms = 0;
    for (std::size_t k = 0; k < c.objects.size(); ++k) {
      if (verified[k] == 0) continue;
      const auto v = Clock::now();
      (void)ObjectCorrespondences(c.objects[k], c.objects[k], options.matching);
      verify_ms += Ms(v, Clock::now()) * static_cast<double>(verified[k]);
    }
    verify.push_back(verify_ms);
  }
  row.verify_ms = Median(verify);
  const LandmarkIndex::ProbeCounts after = shadow.probe_counts();
  const double n = static_cast<double>(std::max(1L, after.queries - before.queries));
  row.to_stored_ms = Median(to_stored);
  row.probe_ms = Median(probes);
  row.window_per_probe = static_cast<double>(after.window_objects - before.window_objects) / n;
  row.verified_per_probe = static_cast<double>(after.verified - before.verified) / n;
  row.sketches_per_probe = static_cast<double>(after.sketches_compared - before.sketches_compared) / n;
  row.bucket_entries_per_probe = static_cast<double>(after.bucket_entries - before.bucket_entries) / n;
  row.candidates = candidates / static_cast<double>(std::max<std::size_t>(1, queries.size()));
  return row;
}

// Synthetic scene i as a hand-made decision: photo i mod photos, perturbed,
// every object an index object founding its own landmark.
Decision SceneDecision(const BenchArgs& args, const std::vector<Photo>& photos, int i) {
  Rng rng(StreamSeed(args.seed, kSceneSeed, static_cast<std::uint64_t>(i)));
  const SceneDescription perturbed =
      Perturb(photos[static_cast<std::size_t>(i) % photos.size()].description, args.noise, rng);
  Decision decision;
  decision.scene = ToStoredScene(perturbed, RobotId{"bench-" + std::to_string(i % kRobots)}, i * kSecondsPerScene);
  decision.scene.id = SceneId{i + 1};
  const std::size_t n_objects = decision.scene.objects.size();
  decision.index_object.assign(n_objects, true);
  decision.landmark_of.reserve(n_objects);
  for (std::size_t k = 0; k < n_objects; ++k) {
    const ObjectKey key{decision.scene.id, static_cast<int>(k)};
    decision.landmark_of.emplace_back(key, key);
  }
  return decision;
}

// The bytes every scene up to `total` can need in the mapped file: Perturb
// only drops objects.
std::size_t DescriptorCapacity(const std::vector<Photo>& photos, int total) {
  std::size_t bytes = 0;
  for (int i = 0; i < total; ++i) {
    bytes += static_cast<std::size_t>(ObjectDescriptors(photos[static_cast<std::size_t>(i) % photos.size()].description)) * 128;
  }
  return bytes;
}

}  // namespace

Status ApplySearch(const std::string& name, LandmarkIndexOptions& index) {
  if (name == "scan") {
    index.search = SketchSearch::kScan;
    return Status::Ok();
  }
  for (const int rows : {1, 2, 3, 4}) {
    for (const int sketches : {1, 2, 3, 4}) {
      const std::string bands = "buckets-r" + std::to_string(rows);
      if (name == bands + "x" + std::to_string(sketches) || (sketches == 1 && name == bands)) {
        index.search = SketchSearch::kBuckets;
        index.band_rows = rows;
        index.band_sketches = sketches;
        return index.Validate();
      }
    }
  }
  return InvalidArgumentError("unknown search '" + name + "' (scan, or buckets-rRxS: R rows a band, S sketches)");
}

int RunOurs(const BenchArgs& args, const std::string& search, const std::vector<Photo>& photos, const QuerySet& q,
            std::map<int, Row>& rows) {
  PlaceDatabaseOptions options;
  Status valid = ApplySearch(search, options.index);
  if (valid.ok()) valid = options.Validate();
  if (!valid.ok()) {
    std::fprintf(stderr, "options: %s\n", valid.message().c_str());
    return 1;
  }
  std::vector<int> sizes = args.sizes;
  std::sort(sizes.begin(), sizes.end());
  const int total = sizes.back();
  std::unique_ptr<MappedDescriptors> mapped;
  if (!args.descriptor_dir.empty()) {
    Result<std::unique_ptr<MappedDescriptors>> made =
        MappedDescriptors::Create(args.descriptor_dir, DescriptorCapacity(photos, total));
    if (!made.ok()) {
      std::fprintf(stderr, "mapped descriptors: %s\n", made.status().message().c_str());
      return 1;
    }
    mapped = std::move(*made);
  }
  PlaceDatabase db(options);
  if (mapped) db.AdoptDescriptorMemory(mapped->memory());
  std::unique_ptr<LandmarkIndex> shadow;
  if (args.breakdown) shadow = std::make_unique<LandmarkIndex>(options.index);
  int filled = 0;
  int next_report = 1;
  const auto fill_start = Clock::now();
  double fill_ms = 0;
  for (int size : sizes) {
    const auto segment_start = Clock::now();
    for (; filled < size; ++filled) {
      Decision decision = SceneDecision(args, photos, filled);
      for (StoredObject& o : decision.scene.objects) {
        if (!mapped) continue;
        Result<cv::Mat> view = mapped->Append(o.descriptors);
        if (!view.ok()) {
          std::fprintf(stderr, "mapped descriptors: %s\n", view.status().message().c_str());
          return 1;
        }
        o.descriptors = *view;
      }
      // The database's own copies (arena or mapping), so that the shadow shares them.
      db.PrepareRestore(decision);
      if (shadow) {
        for (std::size_t k = 0; k < decision.scene.objects.size(); ++k) {
          shadow->Insert(ObjectKey{decision.scene.id, static_cast<int>(k)}, decision.scene.objects[k]);
        }
      }
      db.Restore(std::move(decision));
      if (static_cast<long>(filled + 1) * 10 >= static_cast<long>(next_report) * total) {
        if (mapped) mapped->ReleaseResidentPages();
        std::fprintf(stderr, "  ours (%s) fill %d/%d (%d%%), %.1f s, RSS %.2f GB (anon %.2f)\n", search.c_str(),
                     filled + 1, total, next_report * 10, Ms(fill_start, Clock::now()) / 1000.0, Gb(RssBytes()),
                     Gb(RssAnonBytes()));
        ++next_report;
      }
    }
    fill_ms += Ms(segment_start, Clock::now());
    if (mapped) {
      mapped->ReleaseResidentPages();
      AdviseRandomReads(mapped->memory());  // as storage does once a rebuild is done
    }
    Row& row = rows[size];
    row.size = size;
    row.ours = true;
    row.search = search;
    row.ours_fill_s = fill_ms / 1000.0;
    row.stats = db.stats();
    if (shadow) row.index_bytes = shadow->memory_bytes();
    // One untimed warm-up query (caches), as for the baseline.
    (void)db.Query(q.matched.front(), kMaxResults);
    const long faults = MajorFaults();
    row.o = QueryOurs(db, q, static_cast<int>(photos.size()));
    row.query_major_faults = MajorFaults() - faults;
    row.ours_rss = RssBytes();
    row.ours_rss_anon = RssAnonBytes();
    row.ours_rss_file = RssFileBytes();
    if (shadow) {
      row.bm = Breakdown(*shadow, options, q.matched);
      row.bs = Breakdown(*shadow, options, q.shuffled);
    }
    std::fprintf(stderr, "ours (%s) %d scenes: matched %.2f ms (p99 %.2f), unmatched %.2f / %.2f ms\n",
                 search.c_str(), size, row.o.matched_ms, row.o.matched_p99, row.o.corridor_ms, row.o.shuffled_ms);
  }
  return 0;
}

}  // namespace placerec::bench::scale
