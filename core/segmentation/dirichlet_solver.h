// Grady's random walker [13] as the combinatorial Dirichlet problem on a
// weighted graph, solved with CHOLMOD (SuiteSparse) through Eigen.
//
//   WeightedGraph g{.node_count = 3, .edges = {{0, 1, 1.0}, {1, 2, 1.0}}};
//   std::vector<SeedLabel> seeds = {kForeground, kUnseeded, kBackground};
//   Result<std::vector<double>> p = SolveRandomWalk(g, seeds);  // {1, 0.5, 0}
//
// With L the graph Laplacian, seeds fixed at x_M (1 foreground, 0 background),
// the unseeded potentials solve L_U x_U = -B^T x_M (Grady 2006, eq. 10): the
// probability that a walker starting at each node first reaches a foreground
// seed. Thread-safe (pure function; each call owns its CHOLMOD workspace).
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "core/status.h"

namespace placerec {

enum class SeedLabel : std::uint8_t {
  kUnseeded = 0,
  kForeground = 1,  // the paper's label 1: the superpixel under test
  kBackground = 2,  // the paper's label 2: sky, ground and every known object (V_k)
};

struct WeightedEdge {
  int a = 0;
  int b = 0;
  double weight = 0.0;  // conductance, > 0
};

struct WeightedGraph {
  int node_count = 0;
  std::vector<WeightedEdge> edges;  // undirected, each pair once
};

// Returns, per node, the probability of first reaching a foreground seed
// (seeds themselves get 1 or 0). Unseeded nodes that no seed can reach get 0.
// InvalidArgument when seeds.size() != node_count, an edge is out of range or
// not positive, or there is no foreground or no background seed; Internal if
// the factorization fails.
Result<std::vector<double>> SolveRandomWalk(const WeightedGraph& graph,
                                            std::span<const SeedLabel> seeds);

}  // namespace placerec
