// placerec-bench-scale: query time and memory of the place database against
// the full-SIFT FLANN baseline as the number of stored scenes grows (the
// figures of Fig. 6 of the paper).
//
//   PLACEREC_DATA=/work/shared/data build/bin/placerec-bench-scale
//   build/bin/placerec-bench-scale --sizes 1000,10000 --baseline-sizes 1000 --csv scale.csv
//
// The 66 Strecha photos are described once (Pipeline, default options, and
// SiftExtractor for each photo's full descriptor set). Synthetic scene i is
// photo i mod 66, perturbed so that every scene is distinct: each descriptor
// value gets uniform integer noise in [-noise, noise] (clamped to 0..255),
// each salient object is kept with probability 0.9 and each keypoint moves
// by up to 2 px. The place database is filled with hand-made decisions
// (Restore, no Decide) in which every object is an index object founding its
// own landmark: the worst case for query time. The baseline gets the same
// noise on the photo's full SIFT descriptors.
//
// Only PlaceDatabase::Query and SiftDatabase::Query are timed (extraction
// excluded; the FLANN index is built by an untimed warm-up query). OpenCV
// runs on --opencv-threads threads (1 by default: FLANN's search is single
// threaded, BFMatcher is not); baseline sizes whose estimated peak memory exceeds
// --baseline-budget-gb are skipped and extrapolated, labelled as such.
#include <malloc.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <opencv2/core.hpp>

#include "core/image_decode.h"
#include "core/place_types.h"
#include "core/places/landmark_index.h"
#include "core/places/object_matcher.h"
#include "core/places/place_database.h"
#include "core/places/sift_database.h"
#include "core/segmentation/pipeline.h"
#include "core/sift.h"
#include "tests/bench/bench_support.h"

namespace placerec {
namespace {

namespace fs = std::filesystem;
using bench::AddNoise;
using bench::kJitterPx;
using bench::kKeepObject;
using bench::Median;
using bench::ObjectDescriptors;
using bench::Perturb;
using bench::ReadBytes;
using bench::Rng;
using bench::StreamSeed;
using Clock = std::chrono::steady_clock;

constexpr int kRobots = 50;
constexpr double kSecondsPerScene = 10.0;
constexpr int kMaxResults = 10;

struct BenchArgs {
  std::string data;
  std::vector<int> sizes = {1000, 10000, 100000};
  std::vector<int> baseline_sizes = {1000, 2000, 5000, 10000};
  int queries = 20;
  int noise = 6;
  std::uint64_t seed = 20240;
  double baseline_budget_gb = 12.5;
  bool breakdown = true;
  bool skip_baseline = false;
  int opencv_threads = 1;
  std::string csv;
};

// ---------------------------------------------------------------- helpers

double Ms(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

// kB fields of /proc/self/status ("VmRSS", "VmHWM"), in bytes.
std::size_t ProcStatusBytes(const char* field) {
  std::ifstream in("/proc/self/status");
  std::string line;
  const std::string prefix = std::string(field) + ":";
  while (std::getline(in, line)) {
    if (line.rfind(prefix, 0) == 0) return static_cast<std::size_t>(std::stoull(line.substr(prefix.size()))) * 1024;
  }
  return 0;
}
std::size_t RssBytes() { return ProcStatusBytes("VmRSS"); }
std::size_t PeakRssBytes() { return ProcStatusBytes("VmHWM"); }
// The process's peak over resets of VmHWM.
std::size_t g_peak_before_reset = 0;
std::size_t OverallPeakRssBytes() { return std::max(g_peak_before_reset, PeakRssBytes()); }
// Resets VmHWM to the current RSS (Linux >= 4.0), so that a phase's own peak
// can be read; false if not allowed.
bool ResetPeakRss() {
  g_peak_before_reset = std::max(g_peak_before_reset, PeakRssBytes());
  std::ofstream out("/proc/self/clear_refs");
  out << "5";
  out.flush();
  return static_cast<bool>(out);
}

double Gb(std::size_t bytes) { return static_cast<double>(bytes) / (1024.0 * 1024.0 * 1024.0); }
double Kb(double bytes) { return bytes / 1024.0; }

enum SeedKind : std::uint64_t { kSceneSeed = 1, kSceneSiftSeed = 2, kQuerySeed = 3, kQuerySiftSeed = 4, kShuffleSeed = 5 };

// ---------------------------------------------------------------- photos

struct Photo {
  std::string name;
  SceneDescription description;  // salient objects only are used
  cv::Mat full;                  // every SIFT descriptor of the photo, CV_32F
};

Result<Photo> DescribePhoto(const fs::path& path, Pipeline& pipeline, SiftExtractor& sift) {
  Result<cv::Mat> image = DecodeImage(ReadBytes(path), pipeline.options().limits);
  if (!image.ok()) return image.status();
  Result<SceneDescription> scene = bench::DescribeSalientObjects(*image, pipeline);
  if (!scene.ok()) return scene.status();
  Result<SiftFeatures> features = sift.Extract(*image);
  if (!features.ok()) return features.status();
  Photo photo;
  photo.name = path.parent_path().parent_path().filename().string() + "/" + path.filename().string();
  photo.description = std::move(*scene);
  photo.full = features->descriptors;
  return photo;
}

// The same photo with every descriptor's 128 values permuted and the rows
// shuffled across objects (object sizes kept): the same shape as a matched
// query, but nothing in it should match anything stored.
void ShuffleRows(cv::Mat& m, Rng& rng) {
  for (int r = 0; r < m.rows; ++r) {
    float* row = m.ptr<float>(r);
    for (int c = m.cols - 1; c > 0; --c) std::swap(row[c], row[rng.Below(static_cast<std::uint32_t>(c + 1))]);
  }
}

SceneDescription Shuffled(const SceneDescription& in, Rng& rng) {
  SceneDescription out = in;
  std::vector<cv::Mat> rows;
  for (SalientObject& o : out.salient_objects) {
    o.descriptors = o.descriptors.clone();
    ShuffleRows(o.descriptors, rng);
    for (int r = 0; r < o.descriptors.rows; ++r) rows.push_back(o.descriptors.row(r).clone());
  }
  for (std::size_t k = rows.size(); k > 1; --k) std::swap(rows[k - 1], rows[rng.Below(static_cast<std::uint32_t>(k))]);
  std::size_t next = 0;
  for (SalientObject& o : out.salient_objects) {
    for (int r = 0; r < o.descriptors.rows; ++r) rows[next++].copyTo(o.descriptors.row(r));
  }
  return out;
}

cv::Mat ShuffledFull(const cv::Mat& full, Rng& rng) {
  cv::Mat m = full.clone();
  ShuffleRows(m, rng);
  for (int k = m.rows; k > 1; --k) {
    const int j = static_cast<int>(rng.Below(static_cast<std::uint32_t>(k)));
    if (j != k - 1) {
      cv::Mat tmp = m.row(k - 1).clone();
      m.row(j).copyTo(m.row(k - 1));
      tmp.copyTo(m.row(j));
    }
  }
  return m;
}

// ---------------------------------------------------------------- queries

// The query sets, the same at every size and for both databases.
struct QuerySet {
  std::vector<int> matched_photo;                 // which photo each matched query perturbs
  std::vector<SceneDescription> matched;          // fresh perturbations
  std::vector<cv::Mat> matched_full;              // the same photos' full descriptors, fresh noise (CV_8U)
  std::vector<SceneDescription> corridor;         // another place
  std::vector<cv::Mat> corridor_full;
  std::vector<SceneDescription> shuffled;         // matches nothing, same shape as matched
  std::vector<cv::Mat> shuffled_full;
};

struct Measure {
  double matched_ms = std::nan("");
  double corridor_ms = std::nan("");
  double shuffled_ms = std::nan("");
  int matched_hits = 0;       // top result is a scene of the query's photo
  int matched_found = 0;      // any result
  int corridor_found = 0;     // any result (false positives)
  int shuffled_found = 0;
  double matched_results = 0; // mean results returned
};

bool IsPhoto(SceneId id, int photo, int photos) {
  return static_cast<int>((id.value - 1) % photos) == photo;
}

// ---------------------------------------------------------------- rows

// Where ours spends a query before step 5 (see Breakdown).
struct ProbeBreakdown {
  double probe_ms = std::nan("");      // FindBest of every query object (median)
  double verify_ms = std::nan("");     // of which ratio-test verification (estimate, median)
  double to_stored_ms = std::nan("");  // ToStoredScene of the query (median)
  double window_per_probe = std::nan("");
  double verified_per_probe = std::nan("");
  double candidates = std::nan("");    // scenes voted for (mean)
};

struct Row {
  int size = 0;
  // ours
  bool ours = false;
  Measure o;
  PlaceDatabaseStats stats;
  std::size_t ours_rss = 0;
  double ours_fill_s = 0;
  // breakdown of ours (shadow index): matched and shuffled queries
  ProbeBreakdown bm, bs;
  // baseline
  bool baseline = false;
  std::string baseline_note;  // "measured", "skipped", "extrapolated ..."
  Measure b;
  std::size_t baseline_bytes = 0;
  std::size_t baseline_scenes = 0;
  std::size_t baseline_rows = 0;
  std::size_t baseline_rss = 0;
  std::size_t baseline_peak = 0;
  double baseline_build_s = 0;
};

// ---------------------------------------------------------------- baseline

struct BaselineEstimate {
  double rows = 0;
  double peak_bytes = 0;
};

// Stored rows are CV_32F whatever is added; FLANN keeps a clone of the matrix
// (features_clone) and 2 nodes per row per tree; filling reallocates the
// matrix (old + new copy alive at once).
BaselineEstimate EstimateBaseline(int size, double mean_rows, int kd_trees) {
  BaselineEstimate e;
  e.rows = size * mean_rows;
  const double matrix = e.rows * 128 * sizeof(float);
  const double steady = 2 * matrix + e.rows * (2 * sizeof(int) + kd_trees * 2.0 * 24);
  const double fill = 2 * matrix;
  e.peak_bytes = std::max(steady, fill) + 0.5e9;  // photos, queries, allocator slack
  return e;
}

// The three kinds of query interleaved (matched k, corridor k, shuffled k),
// so that drift on a shared machine hits them alike. `query` runs one query
// and returns its results.
template <typename RunQuery>
Measure Interleaved(const QuerySet& q, int photos, RunQuery query) {
  Measure m;
  std::vector<double> t_m, t_c, t_s;
  double results = 0;
  for (std::size_t k = 0; k < q.matched.size(); ++k) {
    for (int kind = 0; kind < 3; ++kind) {
      const auto a = Clock::now();
      Result<std::vector<Loop>> r = query(kind, k);
      const double ms = Ms(a, Clock::now());
      const bool found = r.ok() && !r->empty();
      if (kind == 0) {
        t_m.push_back(ms);
        if (found) {
          ++m.matched_found;
          m.matched_hits += IsPhoto(r->front().scene, q.matched_photo[k], photos);
          results += static_cast<double>(r->size());
        }
      } else if (kind == 1) {
        t_c.push_back(ms);
        m.corridor_found += found;
      } else {
        t_s.push_back(ms);
        m.shuffled_found += found;
      }
    }
  }
  m.matched_ms = Median(t_m);
  m.corridor_ms = Median(t_c);
  m.shuffled_ms = Median(t_s);
  m.matched_results = results / std::max<std::size_t>(1, q.matched.size());
  return m;
}

Measure QueryBaseline(SiftDatabase& db, const QuerySet& q, int photos) {
  return Interleaved(q, photos, [&](int kind, std::size_t k) {
    const cv::Mat& d = kind == 0 ? q.matched_full[k] : kind == 1 ? q.corridor_full[k] : q.shuffled_full[k];
    return db.Query(d, kMaxResults);
  });
}

int RunBaseline(const BenchArgs& args, const std::vector<Photo>& photos, const QuerySet& q,
                std::map<int, Row>& rows) {
  const SiftDatabaseOptions options;
  double mean_rows = 0;
  for (const Photo& p : photos) mean_rows += p.full.rows;
  mean_rows /= static_cast<double>(photos.size());
  const int n_photos = static_cast<int>(photos.size());
  for (int size : args.baseline_sizes) {
    Row& row = rows[size];
    row.size = size;
    const BaselineEstimate est = EstimateBaseline(size, mean_rows, options.kd_trees);
    if (est.peak_bytes > args.baseline_budget_gb * 1024.0 * 1024.0 * 1024.0) {
      row.baseline_note = "skipped";
      std::fprintf(stderr,
                   "baseline %d scenes: skipped, estimated peak %.1f GB (%.0f rows as CV_32F, matrix + FLANN "
                   "clone + kd-trees) > budget %.1f GB\n",
                   size, Gb(static_cast<std::size_t>(est.peak_bytes)), est.rows, args.baseline_budget_gb);
      continue;
    }
    ResetPeakRss();
    // A fresh database per size, so that the previous FLANN index is not
    // alive while the matrix grows.
    auto db = std::make_unique<SiftDatabase>(options);
    const auto fill_start = Clock::now();
    int next_report = 1;
    for (int i = 0; i < size; ++i) {
      const Photo& photo = photos[static_cast<std::size_t>(i % n_photos)];
      Rng rng(StreamSeed(args.seed, kSceneSiftSeed, static_cast<std::uint64_t>(i)));
      cv::Mat noisy;
      AddNoise(photo.full, args.noise, rng, noisy, CV_8U);
      if (Status s = db->Add(SceneId{i + 1}, RobotId{"bench-" + std::to_string(i % kRobots)},
                             i * kSecondsPerScene, noisy);
          !s.ok()) {
        std::fprintf(stderr, "baseline Add: %s\n", s.message().c_str());
        return 1;
      }
      if (static_cast<long>(i + 1) * 10 >= static_cast<long>(next_report) * size) {
        std::fprintf(stderr, "  baseline fill %d/%d (%d%%), %.1f s, RSS %.2f GB\n", i + 1, size,
                     next_report * 10, Ms(fill_start, Clock::now()) / 1000.0, Gb(RssBytes()));
        ++next_report;
      }
    }
    // Untimed warm-up: builds the FLANN index.
    const auto build_start = Clock::now();
    if (Result<std::vector<Loop>> r = db->Query(q.matched_full.front(), kMaxResults); !r.ok()) {
      std::fprintf(stderr, "baseline warm-up: %s\n", r.status().message().c_str());
      return 1;
    }
    row.baseline_build_s = Ms(build_start, Clock::now()) / 1000.0;
    std::fprintf(stderr, "  baseline %d scenes: FLANN build + warm-up %.1f s, RSS %.2f GB\n", size,
                 row.baseline_build_s, Gb(RssBytes()));
    row.baseline_rss = RssBytes();
    row.b = QueryBaseline(*db, q, n_photos);
    row.baseline = true;
    row.baseline_note = "measured";
    row.baseline_bytes = db->memory_bytes();
    row.baseline_scenes = db->scenes();
    row.baseline_rows = db->descriptors();
    row.baseline_peak = PeakRssBytes();
    db.reset();
    malloc_trim(0);
    std::fprintf(stderr, "baseline %d scenes: matched %.2f ms, unmatched %.2f / %.2f ms\n", size,
                 row.b.matched_ms, row.b.corridor_ms, row.b.shuffled_ms);
  }
  return 0;
}

// ---------------------------------------------------------------- ours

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
          shadow->Insert(ObjectKey{decision.scene.id, static_cast<int>(k)}, decision.scene.objects[k],
                         decision.scene.id);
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

// ---------------------------------------------------------------- report

std::string Fmt(double v, const char* f = "%.2f") {
  if (std::isnan(v)) return "-";
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

int Report(const BenchArgs& args, const std::map<int, Row>& rows, const QuerySet& q, double photo_objects,
           double photo_kept, double photo_full) {
  std::printf("\nplacerec-bench-scale: %zu matched / %zu corridor / %zu shuffled queries per size, noise +-%d, "
              "object keep %.1f, jitter %.0f px, seed %llu, OpenCV threads %d\n",
              q.matched.size(), q.corridor.size(), q.shuffled.size(), args.noise, kKeepObject,
              static_cast<double>(kJitterPx), static_cast<unsigned long long>(args.seed),
              cv::getNumThreads());
  std::printf("photos: %.1f salient objects, %.0f object descriptors, %.0f full SIFT descriptors (means)\n",
              photo_objects, photo_kept, photo_full);
  double qm_obj = 0, qm_desc = 0, qc_obj = 0, qc_desc = 0, qc_full = 0, qm_full = 0;
  for (const SceneDescription& d : q.matched) {
    qm_obj += static_cast<double>(d.salient_objects.size());
    qm_desc += ObjectDescriptors(d);
  }
  for (const SceneDescription& d : q.corridor) {
    qc_obj += static_cast<double>(d.salient_objects.size());
    qc_desc += ObjectDescriptors(d);
  }
  for (const cv::Mat& m : q.matched_full) qm_full += m.rows;
  for (const cv::Mat& m : q.corridor_full) qc_full += m.rows;
  const double nm = static_cast<double>(std::max<std::size_t>(1, q.matched.size()));
  const double nc = static_cast<double>(std::max<std::size_t>(1, q.corridor.size()));
  std::printf("query sizes (means): matched %.1f objects / %.0f object descriptors / %.0f full; corridor %.1f / %.0f / "
              "%.0f; shuffled = matched shapes\n",
              qm_obj / nm, qm_desc / nm, qm_full / nm, qc_obj / nc, qc_desc / nc, qc_full / nc);
  std::printf("ours: every stored object is an index object founding its own landmark (Restore of hand-made "
              "decisions): the WORST CASE for query time.\n");
  const SiftDatabaseOptions sift_options;
  std::printf("baseline: SiftDatabase defaults (FLANN %d kd-trees, %d checks, ratio %.2f); it stores CV_32F whatever "
              "it is given (CV_8U input is converted), plus FLANN's own clone of the matrix.\n\n",
              sift_options.kd_trees, sift_options.checks, sift_options.ratio);

  std::printf("median query ms (extraction excluded) and memory per stored scene\n");
  std::printf("%8s | %8s %8s %8s | %8s %8s %8s | %7s %7s | %9s %9s | %8s %8s\n", "scenes", "ours-m", "ours-uc",
              "ours-us", "sift-m", "sift-uc", "sift-us", "ratio-m", "ratio-u", "ours-KB/s", "sift-KB/s", "RSS-ours",
              "RSS-sift");
  for (const auto& [size, r] : rows) {
    const double ours_per = r.ours ? static_cast<double>(r.stats.memory_bytes) / static_cast<double>(r.stats.scenes)
                                   : std::nan("");
    const double sift_per = r.baseline ? static_cast<double>(r.baseline_bytes) / static_cast<double>(r.baseline_scenes)
                                       : std::nan("");
    const double ratio_m = r.ours && r.baseline ? r.b.matched_ms / r.o.matched_ms : std::nan("");
    const double ratio_u = r.ours && r.baseline ? r.b.shuffled_ms / r.o.shuffled_ms : std::nan("");
    std::printf("%8d | %8s %8s %8s | %8s %8s %8s | %7s %7s | %9s %9s | %8s %8s\n", size,
                Fmt(r.ours ? r.o.matched_ms : std::nan("")).c_str(), Fmt(r.ours ? r.o.corridor_ms : std::nan("")).c_str(),
                Fmt(r.ours ? r.o.shuffled_ms : std::nan("")).c_str(), Fmt(r.baseline ? r.b.matched_ms : std::nan("")).c_str(),
                Fmt(r.baseline ? r.b.corridor_ms : std::nan("")).c_str(),
                Fmt(r.baseline ? r.b.shuffled_ms : std::nan("")).c_str(), Fmt(ratio_m, "%.1f").c_str(),
                Fmt(ratio_u, "%.1f").c_str(), Fmt(Kb(ours_per), "%.1f").c_str(), Fmt(Kb(sift_per), "%.1f").c_str(),
                Fmt(r.ours ? Gb(r.ours_rss) : std::nan(""), "%.2fG").c_str(),
                Fmt(r.baseline ? Gb(r.baseline_rss) : std::nan(""), "%.2fG").c_str());
  }
  std::printf("  m = matched query (fresh perturbation of a stored photo); uc = unmatched, corridor photo; us = "
              "unmatched, shuffled descriptors (same shape as m)\n");
  std::printf("  ratio = baseline / ours at the same size (m and us); KB/s = memory_bytes / scenes; RSS after fill "
              "(+ index build)\n");

  std::printf("\nanswers (of %zu queries): top hit = first result is a scene of the query's photo\n", q.matched.size());
  std::printf("%8s | %-26s | %-26s\n", "scenes", "ours hit/found/fp-uc/fp-us", "sift hit/found/fp-uc/fp-us");
  for (const auto& [size, r] : rows) {
    char a[64] = "-", b[64] = "-";
    if (r.ours) {
      std::snprintf(a, sizeof a, "%d/%d/%d/%d", r.o.matched_hits, r.o.matched_found, r.o.corridor_found,
                    r.o.shuffled_found);
    }
    if (r.baseline) {
      std::snprintf(b, sizeof b, "%d/%d/%d/%d", r.b.matched_hits, r.b.matched_found, r.b.corridor_found,
                    r.b.shuffled_found);
    }
    std::printf("%8d | %-26s | %-26s\n", size, a, b);
  }

  std::printf("\nours in detail (median ms; m = matched, us = unmatched shuffled)\n");
  std::printf("%8s | %8s %8s %9s %6s | %-5s %8s %8s %8s %8s %8s %8s | %6s %9s %7s\n", "scenes", "objects", "landmark",
              "descr", "memGB", "query", "total", "tostore", "probe", "verify", "sketch", "step5", "cands", "window/o",
              "verif/o");
  for (const auto& [size, r] : rows) {
    if (!r.ours) continue;
    for (int kind = 0; kind < 2; ++kind) {
      const ProbeBreakdown& p = kind == 0 ? r.bm : r.bs;
      const double total = kind == 0 ? r.o.matched_ms : r.o.shuffled_ms;
      if (kind == 0) {
        std::printf("%8d | %8zu %8zu %9zu %6.2f | ", size, r.stats.objects, r.stats.landmarks, r.stats.descriptors,
                    Gb(r.stats.memory_bytes));
      } else {
        std::printf("%8s | %8s %8s %9s %6s | ", "", "", "", "", "");
      }
      std::printf("%-5s %8s %8s %8s %8s %8s %8s | %6s %9s %7s\n", kind == 0 ? "m" : "us", Fmt(total).c_str(),
                  Fmt(p.to_stored_ms).c_str(), Fmt(p.probe_ms).c_str(), Fmt(p.verify_ms).c_str(),
                  Fmt(p.probe_ms - p.verify_ms).c_str(), Fmt(total - p.to_stored_ms - p.probe_ms).c_str(),
                  Fmt(p.candidates, "%.1f").c_str(), Fmt(p.window_per_probe, "%.0f").c_str(),
                  Fmt(p.verified_per_probe, "%.1f").c_str());
    }
  }
  std::printf("  tostore = ToStoredScene of the query (inside Query); probe = FindBest of every query object (sketch "
              "shortlist + ratio-test verification), replayed on a shadow LandmarkIndex holding the\n"
              "  same landmarks (separate runs from 'total'); verify = its ratio-test part (estimate: one "
              "ObjectCorrespondences of the object with itself x landmarks verified); sketch = probe - verify;\n"
              "  step5 = total - tostore - probe (candidate comparison + geometric check, by difference); cands = "
              "scenes voted for (step 5 compares at most max_candidates);\n"
              "  window/o, verif/o = LandmarkIndex probe counts: landmarks in the SIFT-count window / verified, per "
              "query object.\n");

  std::printf("\nbaseline in detail\n");
  std::printf("%8s | %-10s %10s %9s %9s %9s\n", "scenes", "status", "rows", "memGB", "peakGB", "build-s");
  for (const auto& [size, r] : rows) {
    if (r.baseline_note.empty()) continue;
    if (r.baseline) {
      std::printf("%8d | %-10s %10zu %9.2f %9.2f %9.1f\n", size, r.baseline_note.c_str(), r.baseline_rows,
                  Gb(r.baseline_bytes), Gb(r.baseline_peak), r.baseline_build_s);
    } else {
      std::printf("%8d | %-10s %10s %9s %9s %9s\n", size, r.baseline_note.c_str(), "-", "-", "-", "-");
    }
  }

  // Extrapolation for the sizes the baseline did not reach.
  const Row* largest = nullptr;
  const Row* second = nullptr;
  for (const auto& [size, r] : rows) {
    if (!r.baseline) continue;
    second = largest;
    largest = &r;
  }
  bool any_extrapolated = false;
  for (const auto& [size, r] : rows) {
    if (r.baseline || largest == nullptr || size <= largest->size || !r.ours) continue;
    if (!any_extrapolated) {
      std::printf("\nEXTRAPOLATION (baseline not measured at these sizes; from the largest measured, %d scenes)\n",
                  largest->size);
      any_extrapolated = true;
    }
    const double f = static_cast<double>(size) / largest->size;
    const double lin_m = largest->b.matched_ms * f;
    const double mem = static_cast<double>(largest->baseline_bytes) * f;
    std::printf("  %d scenes: linear: matched %.2f ms (ratio %.1f), memory %.2f GB (%.1f KB/scene)\n", size, lin_m,
                lin_m / r.o.matched_ms, Gb(static_cast<std::size_t>(mem)),
                Kb(mem / size));
    if (second != nullptr && second->b.matched_ms > 0) {
      const double k = std::log(largest->b.matched_ms / second->b.matched_ms) /
                       std::log(static_cast<double>(largest->size) / second->size);
      const double pow_m = largest->b.matched_ms * std::pow(f, k);
      std::printf("  %d scenes: power-law fit on %d->%d (time ~ N^%.2f): matched %.2f ms (ratio %.1f)\n", size,
                  second->size, largest->size, k, pow_m, pow_m / r.o.matched_ms);
    }
    std::printf("  %d scenes: floor (baseline time does not fall with N): ratio >= %.1f (sift-m at %d / ours-m at %d)\n",
                size, largest->b.matched_ms / r.o.matched_ms, largest->size, size);
  }

  // The goals.
  const auto at = [&](int n) -> const Row* {
    const auto it = rows.find(n);
    return it == rows.end() ? nullptr : &it->second;
  };
  std::printf("\ngoals\n");
  if (const Row* r10 = at(10000); r10 != nullptr && r10->ours) {
    if (r10->baseline) {
      std::printf("  10k: baseline/ours matched %.1fx (goal >= 10x: %s)\n", r10->b.matched_ms / r10->o.matched_ms,
                  r10->b.matched_ms / r10->o.matched_ms >= 10 ? "met" : "NOT met");
    } else if (largest != nullptr) {
      std::printf("  10k: baseline not measured; see EXTRAPOLATION above (floor %.1fx)\n",
                  largest->b.matched_ms / r10->o.matched_ms);
    }
    if (const Row* r100 = at(100000); r100 != nullptr && r100->ours) {
      const double g = r100->o.matched_ms / r10->o.matched_ms;
      const double gu = r100->o.shuffled_ms / r10->o.shuffled_ms;
      std::printf("  ours 10k->100k growth: matched %.2fx, unmatched-shuffled %.2fx, unmatched-corridor %.2fx (goal < "
                  "3x: %s)\n",
                  g, gu, r100->o.corridor_ms / r10->o.corridor_ms, g < 3 ? "met" : "NOT met");
    }
  }

  if (!args.csv.empty()) {
    std::ofstream out(args.csv);
    out << "scenes,ours_matched_ms,ours_unmatched_corridor_ms,ours_unmatched_shuffled_ms,ours_memory_bytes,"
           "ours_bytes_per_scene,ours_rss_bytes,ours_objects,ours_descriptors,ours_landmarks,ours_probe_ms,"
           "ours_window_per_object,ours_verified_per_object,ours_candidates,ours_top_hits,"
           "baseline_status,baseline_matched_ms,baseline_unmatched_corridor_ms,baseline_unmatched_shuffled_ms,"
           "baseline_memory_bytes,baseline_bytes_per_scene,baseline_rss_bytes,baseline_rows,baseline_top_hits,"
           "ratio_matched,queries\n";
    const auto num = [](double v) { return std::isnan(v) ? std::string() : Fmt(v, "%.4f"); };
    for (const auto& [size, r] : rows) {
      out << size << ',';
      if (r.ours) {
        out << num(r.o.matched_ms) << ',' << num(r.o.corridor_ms) << ',' << num(r.o.shuffled_ms) << ','
            << r.stats.memory_bytes << ',' << num(static_cast<double>(r.stats.memory_bytes) / r.stats.scenes) << ','
            << r.ours_rss << ',' << r.stats.objects << ',' << r.stats.descriptors << ',' << r.stats.landmarks << ','
            << num(r.bm.probe_ms) << ',' << num(r.bm.window_per_probe) << ',' << num(r.bm.verified_per_probe)
            << ',' << num(r.bm.candidates) << ',' << r.o.matched_hits << ',';
      } else {
        out << ",,,,,,,,,,,,,,";
      }
      out << (r.baseline_note.empty() ? "not-requested" : r.baseline_note) << ',';
      if (r.baseline) {
        out << num(r.b.matched_ms) << ',' << num(r.b.corridor_ms) << ',' << num(r.b.shuffled_ms) << ','
            << r.baseline_bytes << ',' << num(static_cast<double>(r.baseline_bytes) / r.baseline_scenes) << ','
            << r.baseline_rss << ',' << r.baseline_rows << ',' << r.b.matched_hits << ',';
      } else {
        out << ",,,,,,,,";
      }
      out << (r.ours && r.baseline ? num(r.b.matched_ms / r.o.matched_ms) : std::string()) << ',' << q.matched.size()
          << '\n';
    }
    if (!out) {
      std::fprintf(stderr, "could not write %s\n", args.csv.c_str());
      return 1;
    }
  }
  return 0;
}

// ---------------------------------------------------------------- main

int Run(const BenchArgs& args) {
  const auto start = Clock::now();
  cv::setNumThreads(args.opencv_threads);
  for (const std::vector<int>* v : {&args.sizes, &args.baseline_sizes}) {
    for (int n : *v) {
      if (n < 1) {
        std::fprintf(stderr, "sizes must be positive\n");
        return 2;
      }
    }
  }
  if (args.sizes.empty()) {
    std::fprintf(stderr, "--sizes is empty\n");
    return 2;
  }
  const PipelineOptions pipeline_options;
  if (Status s = pipeline_options.Validate(); !s.ok()) {
    std::fprintf(stderr, "pipeline options: %s\n", s.message().c_str());
    return 1;
  }
  Pipeline pipeline(pipeline_options);
  SiftExtractor sift(pipeline_options.sift);

  std::vector<Photo> photos;
  for (const char* set : {"castle-P30", "Herz-Jesus-P25", "fountain-P11"}) {
    const std::vector<fs::path> paths = bench::SortedJpegs(fs::path(args.data) / "strecha-768" / set / "images");
    if (paths.empty()) {
      std::fprintf(stderr, "no images for %s under %s\n", set, args.data.c_str());
      return 1;
    }
    for (const fs::path& path : paths) {
      Result<Photo> photo = DescribePhoto(path, pipeline, sift);
      if (!photo.ok()) {
        std::fprintf(stderr, "%s: %s\n", path.c_str(), photo.status().message().c_str());
        return 1;
      }
      photos.push_back(std::move(*photo));
    }
  }
  double photo_objects = 0, photo_kept = 0, photo_full = 0;
  for (const Photo& p : photos) {
    photo_objects += static_cast<double>(p.description.salient_objects.size());
    photo_kept += ObjectDescriptors(p.description);
    photo_full += p.full.rows;
  }
  const double np = static_cast<double>(photos.size());
  std::fprintf(stderr, "described %zu photos in %.1f s: %.1f objects, %.0f object descriptors, %.0f full (means)\n",
               photos.size(), Ms(start, Clock::now()) / 1000.0, photo_objects / np, photo_kept / np, photo_full / np);
  const int n_photos = static_cast<int>(photos.size());

  // Queries: the same sets at every size and for both databases.
  QuerySet q;
  const std::vector<fs::path> corridor = bench::SortedJpegs(fs::path(args.data) / "corridor" / "query");
  if (corridor.empty()) {
    std::fprintf(stderr, "no corridor query photos under %s\n", args.data.c_str());
    return 1;
  }
  for (int k = 0; k < args.queries; ++k) {
    // Spread over the photos; every photo is stored once the database holds >= 66 scenes.
    const int p = static_cast<int>((static_cast<long>(k) * n_photos) / args.queries + k) % n_photos;
    Rng rng(StreamSeed(args.seed, kQuerySeed, static_cast<std::uint64_t>(k)));
    q.matched_photo.push_back(p);
    q.matched.push_back(Perturb(photos[static_cast<std::size_t>(p)].description, args.noise, rng));
    Rng rng_full(StreamSeed(args.seed, kQuerySiftSeed, static_cast<std::uint64_t>(k)));
    cv::Mat full;
    AddNoise(photos[static_cast<std::size_t>(p)].full, args.noise, rng_full, full, CV_8U);
    q.matched_full.push_back(full);
    Rng rng_shuffle(StreamSeed(args.seed, kShuffleSeed, static_cast<std::uint64_t>(k)));
    q.shuffled.push_back(Shuffled(q.matched.back(), rng_shuffle));
    q.shuffled_full.push_back(ShuffledFull(photos[static_cast<std::size_t>(p)].full, rng_shuffle));
    const fs::path& cpath =
        corridor[static_cast<std::size_t>((static_cast<long>(k) * static_cast<long>(corridor.size())) / args.queries) %
                 corridor.size()];
    Result<Photo> c = DescribePhoto(cpath, pipeline, sift);
    if (!c.ok()) {
      std::fprintf(stderr, "%s: %s\n", cpath.c_str(), c.status().message().c_str());
      return 1;
    }
    q.corridor.push_back(std::move(c->description));
    q.corridor_full.push_back(c->full);
  }

  std::map<int, Row> rows;
  // Baseline first: its big matrices go back to the system when freed, so
  // the two databases never share the memory budget.
  if (!args.skip_baseline && !args.baseline_sizes.empty()) {
    if (int rc = RunBaseline(args, photos, q, rows); rc != 0) return rc;
  }
  ResetPeakRss();
  if (int rc = RunOurs(args, photos, q, rows); rc != 0) return rc;
  const std::size_t ours_peak = PeakRssBytes();
  const int rc = Report(args, rows, q, photo_objects / np, photo_kept / np, photo_full / np);
  std::printf("\npeak RSS of the phase filling ours (VmHWM): %.2f GB\n", Gb(ours_peak));
  std::printf("peak RSS (VmHWM over the whole run) %.2f GB; wall time %.1f s\n", Gb(OverallPeakRssBytes()),
              Ms(start, Clock::now()) / 1000.0);
  return rc;
}

}  // namespace
}  // namespace placerec

int main(int argc, char** argv) {
  placerec::BenchArgs args;
  args.data = placerec::bench::DefaultDataDir();
  CLI::App app{"Query time and memory of the place database against the full-SIFT FLANN baseline, by size"};
  app.add_option("--data", args.data, "shared data folder (default $PLACEREC_DATA or ../shared/data)");
  app.add_option("--sizes", args.sizes, "stored scenes at which ours is measured (one database grown)")
      ->delimiter(',')
      ->capture_default_str();
  app.add_option("--baseline-sizes", args.baseline_sizes,
                 "stored scenes at which the full-SIFT baseline is measured (subject to --baseline-budget-gb)")
      ->delimiter(',')
      ->capture_default_str();
  app.add_option("--queries", args.queries, "queries of each kind per size")->check(CLI::Range(1, 1000))->capture_default_str();
  app.add_option("--noise", args.noise, "descriptor noise: uniform integer in [-noise, noise]")
      ->check(CLI::Range(0, 128))
      ->capture_default_str();
  app.add_option("--seed", args.seed, "random seed")->capture_default_str();
  app.add_option("--baseline-budget-gb", args.baseline_budget_gb,
                 "skip baseline sizes whose estimated peak memory exceeds this (GiB)")
      ->capture_default_str();
  app.add_flag("!--no-breakdown", args.breakdown, "skip the shadow landmark index (probe counts, probe time)");
  app.add_option("--opencv-threads", args.opencv_threads, "cv::setNumThreads for the whole run")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  app.add_flag("--skip-baseline", args.skip_baseline, "measure ours only");
  app.add_option("--csv", args.csv, "write the rows to this CSV file");
  CLI11_PARSE(app, argc, argv);
  return placerec::Run(args);
}
