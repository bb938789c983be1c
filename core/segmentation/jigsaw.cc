#include "core/segmentation/jigsaw.h"

#include <algorithm>
#include <numeric>
#include <utility>

namespace placerec {
namespace {

constexpr std::uint8_t kNotLarge = 0;
constexpr std::uint8_t kDecidedDirectly = 1;
constexpr std::uint8_t kUndecided = 2;

// Union-find over superpixel indices, for the merge of undecided pairs.
class DisjointSets {
 public:
  explicit DisjointSets(int n) : parent_(static_cast<std::size_t>(n)) {
    std::iota(parent_.begin(), parent_.end(), 0);
  }
  int Find(int v) {
    while (parent_[static_cast<std::size_t>(v)] != v) {
      int& p = parent_[static_cast<std::size_t>(v)];
      p = parent_[static_cast<std::size_t>(p)];
      v = p;
    }
    return v;
  }
  void Union(int a, int b) { parent_[static_cast<std::size_t>(Find(a))] = Find(b); }

 private:
  std::vector<int> parent_;
};

// A similarity probability that the test of `tested` left on a neighbour.
struct Record {
  int tested = 0;
  double probability = 0.0;
};

// One run of the Section II.B procedure over one graph.
class JigsawRun {
 public:
  JigsawRun(const SuperpixelGraph& graph, const SkyGround& sky_ground, RandomWalker& walker,
            const JigsawOptions& options)
      : graph_(graph),
        walker_(walker),
        options_(options),
        n_(graph.size()),
        known_(Size(), false),
        large_(Size(), false),
        tested_(Size(), false),
        records_(Size()),
        sky_ground_(sky_ground) {
    grouping_.large_decision.assign(Size(), kNotLarge);
  }

  Result<Grouping> Run() {
    InitialiseKnown();
    SplitUnknownBySize();
    if (Status s = TestLargeSuperpixels(); !s.ok()) return s;
    DisjointSets groups = MergeUndecidedPairs();
    AssignRegions(groups);
    return std::move(grouping_);
  }

 private:
  std::size_t Size() const { return static_cast<std::size_t>(n_); }
  static std::size_t At(int v) { return static_cast<std::size_t>(v); }

  // V_k starts as the sky and ground.
  void InitialiseKnown() {
    for (int v = 0; v < n_; ++v) {
      known_[At(v)] = sky_ground_.kind[At(v)] != BackgroundKind::kNone;
      if (known_[At(v)]) ++grouping_.stats.known_at_start;
    }
  }

  // "We sort all the superpixels in V_uk based on size and put the first m
  // large superpixels into V_uk,b. The total size of these m superpixels
  // accounts for more than 70% of the total size of all the superpixels in V_uk."
  void SplitUnknownBySize() {
    std::vector<int> unknown;
    for (int v = 0; v < n_; ++v) {
      if (!known_[At(v)]) unknown.push_back(v);
    }
    for (int v : SelectLarge(graph_, unknown, options_.large_area_fraction)) {
      large_[At(v)] = true;
      ++grouping_.stats.large;
    }
    grouping_.stats.small = static_cast<int>(unknown.size()) - grouping_.stats.large;
    // Without any sky or ground there is no label 2 to test against: the
    // largest superpixel, the surest piece, becomes the first known object.
    if (grouping_.stats.known_at_start == 0 && !unknown.empty()) {
      const int first = LargestOf(unknown);
      known_[At(first)] = true;
      tested_[At(first)] = true;
      grouping_.large_decision[At(first)] = kDecidedDirectly;
      ++grouping_.stats.decided_directly;
    }
  }

  int LargestOf(const std::vector<int>& candidates) const {
    return *std::max_element(candidates.begin(), candidates.end(), [&](int a, int b) {
      return graph_.nodes[At(a)].area < graph_.nodes[At(b)].area;
    });
  }

  bool Adjacent(int v, const std::vector<bool>& set) const {
    for (const Adjacency& a : graph_.neighbors[At(v)]) {
      if (set[At(a.node)]) return true;
    }
    return false;
  }

  // V_ut: "for each v_i in V_k, find its untested neighbor v_b in V_uk,b".
  // When no untested large superpixel touches V_k (it is ringed by undecided
  // or small ones), the procedure works inward from the tested ones, and
  // failing that takes the largest untested one.
  std::vector<int> NextUntested() const {
    std::vector<int> untested;
    for (int v = 0; v < n_; ++v) {
      if (large_[At(v)] && !tested_[At(v)] && Adjacent(v, known_)) untested.push_back(v);
    }
    if (!untested.empty()) return untested;
    for (int v = 0; v < n_; ++v) {
      if (large_[At(v)] && !tested_[At(v)] && Adjacent(v, tested_)) untested.push_back(v);
    }
    if (!untested.empty()) return untested;
    int largest = -1;
    for (int v = 0; v < n_; ++v) {
      if (!large_[At(v)] || tested_[At(v)]) continue;
      if (largest < 0 || graph_.nodes[At(v)].area > graph_.nodes[At(largest)].area) largest = v;
    }
    if (largest >= 0) untested.push_back(largest);
    return untested;
  }

  Status TestLargeSuperpixels() {
    for (std::vector<int> batch = NextUntested(); !batch.empty(); batch = NextUntested()) {
      std::stable_sort(batch.begin(), batch.end(), [&](int a, int b) {
        return graph_.nodes[At(a)].area > graph_.nodes[At(b)].area;
      });
      for (int v : batch) {
        if (Status s = TestOne(v); !s.ok()) return s;
      }
    }
    return Status::Ok();
  }

  // "Set a seed with label=1 in v_j and set a set of seeds with label=2 in
  // each v_i in V_k and run the random walks algorithm to get the similarity
  // probabilities for all the unseeded superpixels in V_uk."
  Status TestOne(int j) {
    std::vector<SeedLabel> seeds(Size(), SeedLabel::kUnseeded);
    for (int v = 0; v < n_; ++v) {
      if (known_[At(v)]) seeds[At(v)] = SeedLabel::kBackground;
    }
    seeds[At(j)] = SeedLabel::kForeground;
    Result<std::vector<double>> probabilities = walker_.SuperpixelProbabilities(seeds);
    if (!probabilities.ok()) return probabilities.status();
    ++grouping_.stats.tests;
    tested_[At(j)] = true;

    // "If a neighbor v_n in V_uk,b has high probabilities ... the similarity
    // probabilities relating to v_j is recorded in v_n and v_j is put into
    // V_ud"; small neighbours record theirs for the last step.
    bool similar_large_neighbour = false;
    for (int n : Neighbours(j, /*only_unknown=*/true, /*only_large=*/false)) {
      const double p = (*probabilities)[At(n)];
      records_[At(n)].push_back(Record{j, p});
      if (large_[At(n)] && p > options_.high_probability) similar_large_neighbour = true;
    }
    if (similar_large_neighbour) {
      grouping_.large_decision[At(j)] = kUndecided;
      ++grouping_.stats.undecided;
    } else {
      // "v_j looks totally different from its neighbors ... directly put into V_k."
      known_[At(j)] = true;
      grouping_.large_decision[At(j)] = kDecidedDirectly;
      ++grouping_.stats.decided_directly;
    }
    return Status::Ok();
  }

  // The neighbours of v. A large superpixel also counts as a neighbour when
  // only one small one lies between: the slivers that superpixel methods
  // leave along colour edges are "details or noise" and must not hide two
  // pieces of one object from each other. With only_unknown, superpixels of
  // V_k are neither listed nor passed through; with only_large, small
  // neighbours are passed through but not listed.
  std::vector<int> Neighbours(int v, bool only_unknown, bool only_large) const {
    const auto eligible = [&](int n) { return !(only_unknown && known_[At(n)]); };
    std::vector<int> out;
    for (const Adjacency& a : graph_.neighbors[At(v)]) {
      if (!eligible(a.node)) continue;
      if (large_[At(a.node)]) {
        out.push_back(a.node);
        continue;
      }
      if (!only_large) out.push_back(a.node);
      for (const Adjacency& b : graph_.neighbors[At(a.node)]) {
        if (b.node != v && large_[At(b.node)] && eligible(b.node)) out.push_back(b.node);
      }
    }
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
    return out;
  }

  // The probability that the test of `tested` recorded on `on`, or -1.
  double RecordedProbability(int on, int tested) const {
    for (const Record& r : records_[At(on)]) {
      if (r.tested == tested) return r.probability;
    }
    return -1.0;
  }

  // "For each superpixel in V_ud, find its undecided neighbors, see if any two
  // of them both agree that they look similar to each other. If there exists a
  // similar pair of superpixels, then merge them together."
  DisjointSets MergeUndecidedPairs() {
    DisjointSets groups(n_);
    for (int u = 0; u < n_; ++u) {
      if (grouping_.large_decision[At(u)] != kUndecided) continue;
      for (const int w : Neighbours(u, /*only_unknown=*/false, /*only_large=*/true)) {
        if (w <= u || grouping_.large_decision[At(w)] != kUndecided) continue;
        if (RecordedProbability(w, u) > options_.high_probability &&
            RecordedProbability(u, w) > options_.high_probability) {
          groups.Union(u, w);
          ++grouping_.stats.merged_pairs;
        }
      }
    }
    return groups;
  }

  int NewRegion(RegionKind kind) {
    grouping_.region_kind.push_back(kind);
    return grouping_.region_count() - 1;
  }

  void AssignRegions(DisjointSets& groups) {
    grouping_.region_of.assign(Size(), -1);
    grouping_.piece_of.resize(Size());
    std::iota(grouping_.piece_of.begin(), grouping_.piece_of.end(), 0);
    AssignBackground();
    std::vector<int> region_of_root(Size(), -1);
    for (int v = 0; v < n_; ++v) {
      if (!large_[At(v)]) continue;
      int& root_region = region_of_root[At(groups.Find(v))];
      if (root_region < 0) root_region = NewRegion(RegionKind::kObject);
      grouping_.region_of[At(v)] = root_region;
    }
    AssignSmallByRecords();
    AssignRemainingSmall();
  }

  void AssignBackground() {
    int sky = -1;
    int ground = -1;
    for (int v = 0; v < n_; ++v) {
      const BackgroundKind kind = sky_ground_.kind[At(v)];
      if (kind == BackgroundKind::kSky) {
        if (sky < 0) sky = NewRegion(RegionKind::kSky);
        grouping_.region_of[At(v)] = sky;
      } else if (kind == BackgroundKind::kGround) {
        if (ground < 0) ground = NewRegion(RegionKind::kGround);
        grouping_.region_of[At(v)] = ground;
      }
    }
  }

  // "If a small superpixel has low similarity probability to all its large
  // neighbors, it is treated as an independent small object. If it has high
  // similarity probabilities to one large neighbor, assign it to that large
  // superpixel. If ... to multiple large neighbors, assign it to the one with
  // highest similarity probabilities."
  void AssignSmallByRecords() {
    for (int v = 0; v < n_; ++v) {
      if (grouping_.region_of[At(v)] >= 0 || records_[At(v)].empty()) continue;
      const Record* best = nullptr;
      for (const Record& r : records_[At(v)]) {
        if (best == nullptr || r.probability > best->probability) best = &r;
      }
      if (best->probability > options_.high_probability) {
        grouping_.region_of[At(v)] = grouping_.region_of[At(best->tested)];
        grouping_.piece_of[At(v)] = best->tested;
        ++grouping_.stats.small_assigned;
      } else {
        grouping_.region_of[At(v)] = NewRegion(RegionKind::kObject);
        ++grouping_.stats.small_independent;
      }
    }
  }

  // "Repeat this until all superpixels are processed": small superpixels with
  // no record (none of their neighbours was tested) join their most similar
  // neighbouring object, layer by layer inward, or stand alone.
  void AssignRemainingSmall() {
    bool progress = true;
    while (progress) {
      progress = false;
      std::vector<std::pair<int, int>> joins;  // (superpixel, neighbour joined) this layer
      for (int v = 0; v < n_; ++v) {
        if (grouping_.region_of[At(v)] >= 0) continue;
        const int neighbour = MostSimilarObjectNeighbour(v);
        if (neighbour >= 0) joins.emplace_back(v, neighbour);
      }
      for (const auto& [v, neighbour] : joins) {
        grouping_.region_of[At(v)] = grouping_.region_of[At(neighbour)];
        grouping_.piece_of[At(v)] = grouping_.piece_of[At(neighbour)];
        ++grouping_.stats.small_assigned;
        progress = true;
      }
    }
    for (int v = 0; v < n_; ++v) {
      if (grouping_.region_of[At(v)] >= 0) continue;
      grouping_.region_of[At(v)] = NewRegion(RegionKind::kObject);
      ++grouping_.stats.small_independent;
    }
  }

  // The neighbour in an object region closest by eq. (2), if it is closer
  // than small_similar_distance; else -1.
  int MostSimilarObjectNeighbour(int v) const {
    int best = -1;
    double best_distance = options_.small_similar_distance;
    for (const Adjacency& a : graph_.neighbors[At(v)]) {
      const int region = grouping_.region_of[At(a.node)];
      if (region < 0 || grouping_.region_kind[At(region)] != RegionKind::kObject) continue;
      const double d = CylindricalDistance(graph_.nodes[At(v)].mean_colour,
                                           graph_.nodes[At(a.node)].mean_colour);
      if (d < best_distance) {
        best_distance = d;
        best = a.node;
      }
    }
    return best;
  }

  const SuperpixelGraph& graph_;
  RandomWalker& walker_;
  const JigsawOptions& options_;
  const int n_;
  std::vector<bool> known_;   // V_k
  std::vector<bool> large_;   // V_uk,b
  std::vector<bool> tested_;  // large superpixels already tested
  std::vector<std::vector<Record>> records_;  // probabilities recorded on each superpixel
  const SkyGround& sky_ground_;
  Grouping grouping_;
};

}  // namespace

Status JigsawOptions::Validate() const {
  if (large_area_fraction <= 0.0 || large_area_fraction > 1.0) {
    return InvalidArgumentError("large area fraction must be in (0, 1]");
  }
  if (high_probability <= 0.0 || high_probability >= 1.0) {
    return InvalidArgumentError("high probability threshold must be in (0, 1)");
  }
  if (small_similar_distance < 0.0) {
    return InvalidArgumentError("small similar distance must be >= 0");
  }
  return Status::Ok();
}

std::vector<int> SelectLarge(const SuperpixelGraph& graph, std::vector<int> candidates,
                             double fraction) {
  double total = 0.0;
  for (int v : candidates) total += graph.nodes[static_cast<std::size_t>(v)].area;
  std::stable_sort(candidates.begin(), candidates.end(), [&](int a, int b) {
    return graph.nodes[static_cast<std::size_t>(a)].area > graph.nodes[static_cast<std::size_t>(b)].area;
  });
  double cumulative = 0.0;
  std::size_t m = 0;
  while (m < candidates.size() && !(cumulative > fraction * total)) {
    cumulative += graph.nodes[static_cast<std::size_t>(candidates[m])].area;
    ++m;
  }
  candidates.resize(m);
  return candidates;
}

Result<Grouping> GroupSuperpixels(const SuperpixelGraph& graph, const SkyGround& sky_ground,
                                  RandomWalker& walker, const JigsawOptions& options) {
  return JigsawRun(graph, sky_ground, walker, options).Run();
}

}  // namespace placerec
