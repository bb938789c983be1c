// One database asked the three query sets at one size: matched k, corridor k
// and shuffled k interleaved, so that drift on a shared machine hits them
// alike; the median time of each kind and what the answers found.
#pragma once

#include <algorithm>
#include <cstddef>
#include <vector>

#include "core/place_types.h"
#include "core/status.h"
#include "tests/bench/bench_support.h"
#include "tests/bench/scale/scale_bench.h"
#include "tests/bench/scale/scenes.h"

namespace placerec::bench::scale {

// Scene ids are 1 + the index of the synthetic scene, whose photo is index mod photos.
inline bool IsPhoto(SceneId id, int photo, int photos) {
  return static_cast<int>((id.value - 1) % photos) == photo;
}

// `query(kind, k)` runs query k of kind 0 (matched), 1 (corridor) or 2
// (shuffled) and returns its results.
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
  m.matched_p99 = Quantile(t_m, 0.99);
  m.corridor_p99 = Quantile(t_c, 0.99);
  m.shuffled_p99 = Quantile(t_s, 0.99);
  m.matched_results = results / std::max<std::size_t>(1, q.matched.size());
  return m;
}

}  // namespace placerec::bench::scale
