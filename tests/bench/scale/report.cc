#include "tests/bench/scale/report.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>

#include <opencv2/core.hpp>

#include "core/places/sift_database.h"
#include "tests/bench/bench_support.h"
#include "tests/bench/scale/process_memory.h"

namespace placerec::bench::scale {
namespace {

std::string Fmt(double v, const char* f = "%.2f") {
  if (std::isnan(v)) return "-";
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

// The largest and the second largest size the baseline was measured at.
struct MeasuredBaseline {
  const Row* largest = nullptr;
  const Row* second = nullptr;
};

MeasuredBaseline LargestMeasured(const std::map<int, Row>& rows) {
  MeasuredBaseline m;
  for (const auto& [size, r] : rows) {
    if (!r.baseline) continue;
    m.second = m.largest;
    m.largest = &r;
  }
  return m;
}

// The set-up, then the median query times and memory per scene of both databases.
void PrintQueryTimes(const BenchArgs& args, const std::map<int, Row>& rows, const QuerySet& q, double photo_objects,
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
}

void PrintAnswers(const std::map<int, Row>& rows, const QuerySet& q) {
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
}

void PrintOursDetail(const std::map<int, Row>& rows) {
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
}

void PrintBaselineDetail(const std::map<int, Row>& rows) {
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
}

// The sizes the baseline did not reach, from its largest measured ones.
void PrintExtrapolation(const std::map<int, Row>& rows, const MeasuredBaseline& measured) {
  const Row* largest = measured.largest;
  const Row* second = measured.second;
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
}

// The goals: 10x the baseline at 10,000 scenes, under 3x growth to 100,000.
void PrintGoals(const std::map<int, Row>& rows, const Row* largest) {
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
}

bool WriteCsv(const std::string& path, const std::map<int, Row>& rows, const QuerySet& q) {
  std::ofstream out(path);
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
    std::fprintf(stderr, "could not write %s\n", path.c_str());
    return false;
  }
  return true;
}

}  // namespace

int Report(const BenchArgs& args, const std::map<int, Row>& rows, const QuerySet& q, double photo_objects,
           double photo_kept, double photo_full) {
  PrintQueryTimes(args, rows, q, photo_objects, photo_kept, photo_full);
  PrintAnswers(rows, q);
  PrintOursDetail(rows);
  PrintBaselineDetail(rows);
  const MeasuredBaseline measured = LargestMeasured(rows);
  PrintExtrapolation(rows, measured);
  PrintGoals(rows, measured.largest);
  if (!args.csv.empty() && !WriteCsv(args.csv, rows, q)) return 1;
  return 0;
}

}  // namespace placerec::bench::scale
