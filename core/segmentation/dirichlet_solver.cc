#include "core/segmentation/dirichlet_solver.h"

#include <algorithm>
#include <cmath>
#include <exception>
#include <new>
#include <numeric>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/CholmodSupport>
#include <Eigen/Core>
#include <Eigen/SparseCore>

namespace placerec {
namespace {

using SparseMatrix = Eigen::SparseMatrix<double>;
// Only the lower triangle of the symmetric L_U is stored and read. Simplicial
// rather than supernodal: on these planar, low-degree graphs (and with the
// reference BLAS CHOLMOD links here) supernodal was ~2x slower on a 128x85
// lattice. LL^T rather than LDL^T: CHOLMOD's simplicial LL^T factorized the
// same lattice ~2.5x faster (7 vs 18 ms), and L_U is positive definite.
using Solver = Eigen::CholmodSimplicialLLT<SparseMatrix, Eigen::Lower>;

constexpr int kExcluded = -1;  // a node with no row in L_U

bool IsSeed(SeedLabel label) { return label != SeedLabel::kUnseeded; }

Status ValidateInput(const WeightedGraph& graph, std::span<const SeedLabel> seeds) {
  if (graph.node_count < 0) return InvalidArgumentError("negative node_count");
  if (seeds.size() != static_cast<std::size_t>(graph.node_count)) {
    return InvalidArgumentError("seeds.size() " + std::to_string(seeds.size()) +
                                " != node_count " + std::to_string(graph.node_count));
  }
  bool has_foreground = false;
  bool has_background = false;
  for (const SeedLabel label : seeds) {
    switch (label) {
      case SeedLabel::kUnseeded: break;
      case SeedLabel::kForeground: has_foreground = true; break;
      case SeedLabel::kBackground: has_background = true; break;
      default: return InvalidArgumentError("unknown seed label");
    }
  }
  // Grady's potentials are only defined with both boundary values present.
  if (!has_foreground) return InvalidArgumentError("no foreground seed");
  if (!has_background) return InvalidArgumentError("no background seed");
  for (std::size_t e = 0; e < graph.edges.size(); ++e) {
    const WeightedEdge& edge = graph.edges[e];
    if (edge.a < 0 || edge.a >= graph.node_count || edge.b < 0 || edge.b >= graph.node_count) {
      return InvalidArgumentError("edge " + std::to_string(e) + " has a node out of range");
    }
    // A conductance must be positive and finite for L_U to be positive definite
    // (NaN fails the comparison too).
    if (!(edge.weight > 0.0) || !std::isfinite(edge.weight)) {
      return InvalidArgumentError("edge " + std::to_string(e) + " has a non-positive weight");
    }
  }
  return Status::Ok();
}

// Union-find with path halving and union by size.
class DisjointSets final {
 public:
  explicit DisjointSets(int count) : parent_(static_cast<std::size_t>(count)),
                                     size_(static_cast<std::size_t>(count), 1) {
    std::iota(parent_.begin(), parent_.end(), 0);
  }

  int Find(int x) {
    while (parent_[x] != x) {
      parent_[x] = parent_[parent_[x]];
      x = parent_[x];
    }
    return x;
  }

  void Union(int x, int y) {
    x = Find(x);
    y = Find(y);
    if (x == y) return;
    if (size_[x] < size_[y]) std::swap(x, y);
    parent_[y] = x;
    size_[x] += size_[y];
  }

 private:
  std::vector<int> parent_;
  std::vector<int> size_;
};

// Row of each node in L_U, or kExcluded for seeds and for unseeded nodes whose
// connected component (through unseeded nodes) touches no seed: no walker from
// there ever reaches a seed, their rows of L_U would form a singular block
// (Grady 2006 assumes every component holds a seed), and the header gives them 0.
std::vector<int> SystemRows(const WeightedGraph& graph, std::span<const SeedLabel> seeds) {
  DisjointSets components(graph.node_count);
  for (const WeightedEdge& edge : graph.edges) {
    if (!IsSeed(seeds[edge.a]) && !IsSeed(seeds[edge.b])) components.Union(edge.a, edge.b);
  }
  std::vector<bool> touches_seed(static_cast<std::size_t>(graph.node_count), false);
  for (const WeightedEdge& edge : graph.edges) {
    const bool a_seeded = IsSeed(seeds[edge.a]);
    const bool b_seeded = IsSeed(seeds[edge.b]);
    if (a_seeded != b_seeded) touches_seed[components.Find(a_seeded ? edge.b : edge.a)] = true;
  }
  std::vector<int> rows(static_cast<std::size_t>(graph.node_count), kExcluded);
  int next_row = 0;
  for (int v = 0; v < graph.node_count; ++v) {
    if (!IsSeed(seeds[v]) && touches_seed[components.Find(v)]) rows[v] = next_row++;
  }
  return rows;
}

struct LinearSystem {
  SparseMatrix laplacian;  // L_U, lower triangle
  Eigen::VectorXd rhs;     // -B^T x_M
};

// Grady 2006, eq. (10): L = D - W split into seeded (M) and unseeded (U)
// blocks; with x_M = 1 on foreground seeds and 0 on background, -B^T x_M is,
// per unseeded node, the total conductance to foreground seeds.
LinearSystem BuildSystem(const WeightedGraph& graph, std::span<const SeedLabel> seeds,
                         const std::vector<int>& rows, int unknowns) {
  Eigen::VectorXd degree = Eigen::VectorXd::Zero(unknowns);
  LinearSystem system{SparseMatrix(unknowns, unknowns), Eigen::VectorXd::Zero(unknowns)};
  std::vector<Eigen::Triplet<double>> triplets;
  triplets.reserve(graph.edges.size() + static_cast<std::size_t>(unknowns));
  for (const WeightedEdge& edge : graph.edges) {
    // A self-loop adds w to both D and W: it cancels out of the Laplacian.
    if (edge.a == edge.b) continue;
    const int ra = rows[edge.a];
    const int rb = rows[edge.b];
    if (ra != kExcluded) degree[ra] += edge.weight;
    if (rb != kExcluded) degree[rb] += edge.weight;
    if (ra != kExcluded && rb != kExcluded) {
      triplets.emplace_back(std::max(ra, rb), std::min(ra, rb), -edge.weight);
    } else if (ra != kExcluded && seeds[edge.b] == SeedLabel::kForeground) {
      system.rhs[ra] += edge.weight;
    } else if (rb != kExcluded && seeds[edge.a] == SeedLabel::kForeground) {
      system.rhs[rb] += edge.weight;
    }
  }
  for (int r = 0; r < unknowns; ++r) triplets.emplace_back(r, r, degree[r]);
  // Duplicate (parallel) edges sum, as parallel conductances do.
  system.laplacian.setFromTriplets(triplets.begin(), triplets.end());
  return system;
}

Result<Eigen::VectorXd> SolveSystem(const LinearSystem& system) {
  Solver solver;
  solver.analyzePattern(system.laplacian);
  // Eigen reports Success after analysis whatever CHOLMOD said: ask CHOLMOD.
  if (solver.cholmod().status < CHOLMOD_OK) {
    return InternalError("CHOLMOD analysis failed, status " +
                         std::to_string(solver.cholmod().status));
  }
  solver.factorize(system.laplacian);
  if (solver.info() != Eigen::Success) {
    return InternalError("CHOLMOD factorization of L_U failed (not positive definite?)");
  }
  Eigen::VectorXd x = solver.solve(system.rhs);
  if (solver.info() != Eigen::Success) return InternalError("CHOLMOD solve failed");
  if (!x.allFinite()) return InternalError("CHOLMOD solve produced non-finite potentials");
  return x;
}

Result<std::vector<double>> Solve(const WeightedGraph& graph, std::span<const SeedLabel> seeds) {
  const std::vector<int> rows = SystemRows(graph, seeds);
  const int unknowns = static_cast<int>(std::count_if(
      rows.begin(), rows.end(), [](int r) { return r != kExcluded; }));

  std::vector<double> potentials(static_cast<std::size_t>(graph.node_count), 0.0);
  for (int v = 0; v < graph.node_count; ++v) {
    if (seeds[v] == SeedLabel::kForeground) potentials[v] = 1.0;
  }
  if (unknowns == 0) return potentials;

  Result<Eigen::VectorXd> x = SolveSystem(BuildSystem(graph, seeds, rows, unknowns));
  if (!x.ok()) return x.status();
  for (int v = 0; v < graph.node_count; ++v) {
    // The exact solution lies in [0, 1] (maximum principle); rounding may not.
    if (rows[v] != kExcluded) potentials[v] = std::clamp((*x)[rows[v]], 0.0, 1.0);
  }
  return potentials;
}

}  // namespace

Result<std::vector<double>> SolveRandomWalk(const WeightedGraph& graph,
                                            std::span<const SeedLabel> seeds) {
  if (Status status = ValidateInput(graph, seeds); !status.ok()) return status;
  try {
    return Solve(graph, seeds);
  } catch (const std::bad_alloc&) {
    return ResourceExhaustedError("out of memory building or factorizing L_U");
  } catch (const std::exception& e) {
    return InternalError(std::string("random walk solve failed: ") + e.what());
  }
}

}  // namespace placerec
