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
  row.candidates = candidates / static_cast<double>(std::max<std::size_t>(1, queries.size()));
  return row;
}

}  // namespace

int RunOurs(const BenchArgs& args, const std::vector<Photo>& photos, const QuerySet& q,
            std::map<int, Row>& rows) {
  PlaceDatabaseOptions options;
  if (Status s = options.Validate(); !s.ok()) {
    std::fprintf(stderr, "options: %s\n", s.message().c_str());
    return 1;
  }
  PlaceDatabase db(options);
  std::unique_ptr<LandmarkIndex> shadow;
  if (args.breakdown) shadow = std::make_unique<LandmarkIndex>(options.index);
  const int n_photos = static_cast<int>(photos.size());
  std::vector<int> sizes = args.sizes;
  std::sort(sizes.begin(), sizes.end());
  const int total = sizes.back();
  int filled = 0;
  int next_report = 1;
  const auto fill_start = Clock::now();
  double fill_ms = 0;
  for (int size : sizes) {
    const auto segment_start = Clock::now();
    for (; filled < size; ++filled) {
      const int i = filled;
      Rng rng(StreamSeed(args.seed, kSceneSeed, static_cast<std::uint64_t>(i)));
      const SceneDescription perturbed =
          Perturb(photos[static_cast<std::size_t>(i % n_photos)].description, args.noise, rng);
      Decision decision;
      decision.scene = ToStoredScene(perturbed, RobotId{"bench-" + std::to_string(i % kRobots)},
                                     i * kSecondsPerScene);
      decision.scene.id = SceneId{i + 1};
      const std::size_t n_objects = decision.scene.objects.size();
      decision.index_object.assign(n_objects, true);
      decision.landmark_of.reserve(n_objects);
      for (std::size_t k = 0; k < n_objects; ++k) {
        const ObjectKey key{decision.scene.id, static_cast<int>(k)};
        decision.landmark_of.emplace_back(key, key);
      }
      db.Restore(decision);
      if (shadow) {
        for (std::size_t k = 0; k < n_objects; ++k) {
          shadow->Insert(ObjectKey{decision.scene.id, static_cast<int>(k)}, decision.scene.objects[k]);
        }
      }
      if (static_cast<long>(filled + 1) * 10 >= static_cast<long>(next_report) * total) {
        std::fprintf(stderr, "  ours fill %d/%d (%d%%), %.1f s, RSS %.2f GB\n", filled + 1, total,
                     next_report * 10, Ms(fill_start, Clock::now()) / 1000.0, Gb(RssBytes()));
        ++next_report;
      }
    }
    fill_ms += Ms(segment_start, Clock::now());
    Row& row = rows[size];
    row.size = size;
    row.ours = true;
    row.ours_fill_s = fill_ms / 1000.0;
    row.ours_rss = RssBytes();
    row.stats = db.stats();
    // One untimed warm-up query (caches), as for the baseline.
    (void)db.Query(q.matched.front(), kMaxResults);
    row.o = QueryOurs(db, q, n_photos);
    if (shadow) {
      row.bm = Breakdown(*shadow, options, q.matched);
      row.bs = Breakdown(*shadow, options, q.shuffled);
    }
    std::fprintf(stderr, "ours %d scenes: matched %.2f ms, unmatched %.2f / %.2f ms\n", size, row.o.matched_ms,
                 row.o.corridor_ms, row.o.shuffled_ms);
  }
  return 0;
}

}  // namespace placerec::bench::scale
