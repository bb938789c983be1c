#include "core/segmentation/dirichlet_solver.h"

#include <limits>
#include <vector>

#include <gtest/gtest.h>

namespace placerec {
namespace {

constexpr SeedLabel kF = SeedLabel::kForeground;
constexpr SeedLabel kB = SeedLabel::kBackground;
constexpr SeedLabel kU = SeedLabel::kUnseeded;

// 0 - 1 - ... - (n-1), edge i joining i and i+1 with weights[i].
WeightedGraph PathGraph(const std::vector<double>& weights) {
  WeightedGraph graph;
  graph.node_count = static_cast<int>(weights.size()) + 1;
  for (int i = 0; i + 1 < graph.node_count; ++i) graph.edges.push_back({i, i + 1, weights[i]});
  return graph;
}

// Foreground at node 0, background at the last node.
std::vector<SeedLabel> EndSeeds(int node_count) {
  std::vector<SeedLabel> seeds(static_cast<std::size_t>(node_count), kU);
  seeds.front() = kF;
  seeds.back() = kB;
  return seeds;
}

TEST(DirichletSolverTest, HeaderExample) {
  const WeightedGraph graph{.node_count = 3, .edges = {{0, 1, 1.0}, {1, 2, 1.0}}};
  const std::vector<SeedLabel> seeds = {kF, kU, kB};
  Result<std::vector<double>> p = SolveRandomWalk(graph, seeds);
  ASSERT_TRUE(p.ok()) << p.status().ToString();
  ASSERT_EQ(p->size(), 3u);
  EXPECT_EQ((*p)[0], 1.0);
  EXPECT_NEAR((*p)[1], 0.5, 1e-12);
  EXPECT_EQ((*p)[2], 0.0);
}

TEST(DirichletSolverTest, UnitWeightPathIsLinear) {
  constexpr int kNodes = 11;
  const WeightedGraph graph = PathGraph(std::vector<double>(kNodes - 1, 1.0));
  Result<std::vector<double>> p = SolveRandomWalk(graph, EndSeeds(kNodes));
  ASSERT_TRUE(p.ok()) << p.status().ToString();
  for (int i = 0; i < kNodes; ++i) {
    EXPECT_NEAR((*p)[i], 1.0 - static_cast<double>(i) / (kNodes - 1), 1e-9) << "node " << i;
  }
}

// Current through resistors in series is the same everywhere, so the potential
// at node i is the resistance (1/w) from i to the background end over the total.
TEST(DirichletSolverTest, WeightedPathFollowsSeriesResistors) {
  const std::vector<double> weights = {2.0, 0.5, 1.0, 4.0, 0.25, 3.0};
  const WeightedGraph graph = PathGraph(weights);
  Result<std::vector<double>> p = SolveRandomWalk(graph, EndSeeds(graph.node_count));
  ASSERT_TRUE(p.ok()) << p.status().ToString();
  double total = 0.0;
  for (const double w : weights) total += 1.0 / w;
  for (int i = 0; i < graph.node_count; ++i) {
    double downstream = 0.0;
    for (std::size_t e = static_cast<std::size_t>(i); e < weights.size(); ++e) {
      downstream += 1.0 / weights[e];
    }
    EXPECT_NEAR((*p)[i], downstream / total, 1e-9) << "node " << i;
  }
}

TEST(DirichletSolverTest, WeakBridgeSeparatesTwoCliques) {
  constexpr int kCliqueSize = 6;
  WeightedGraph graph{.node_count = 2 * kCliqueSize, .edges = {}};
  for (int offset : {0, kCliqueSize}) {
    for (int i = 0; i < kCliqueSize; ++i) {
      for (int j = i + 1; j < kCliqueSize; ++j) graph.edges.push_back({offset + i, offset + j, 1.0});
    }
  }
  graph.edges.push_back({kCliqueSize - 1, kCliqueSize, 1e-3});
  std::vector<SeedLabel> seeds(static_cast<std::size_t>(graph.node_count), kU);
  seeds[0] = kF;
  seeds[2 * kCliqueSize - 1] = kB;
  Result<std::vector<double>> p = SolveRandomWalk(graph, seeds);
  ASSERT_TRUE(p.ok()) << p.status().ToString();
  for (int i = 0; i < kCliqueSize; ++i) EXPECT_GT((*p)[i], 0.99) << "node " << i;
  for (int i = kCliqueSize; i < 2 * kCliqueSize; ++i) EXPECT_LT((*p)[i], 0.01) << "node " << i;
}

TEST(DirichletSolverTest, UnreachableNodesGetZero) {
  // 0(F) - 1 - 2(B); 3 isolated; 4 - 5 a component with no seed.
  const WeightedGraph graph{.node_count = 6, .edges = {{0, 1, 1.0}, {1, 2, 1.0}, {4, 5, 2.0}}};
  const std::vector<SeedLabel> seeds = {kF, kU, kB, kU, kU, kU};
  Result<std::vector<double>> p = SolveRandomWalk(graph, seeds);
  ASSERT_TRUE(p.ok()) << p.status().ToString();
  EXPECT_NEAR((*p)[1], 0.5, 1e-12);
  EXPECT_EQ((*p)[3], 0.0);
  EXPECT_EQ((*p)[4], 0.0);
  EXPECT_EQ((*p)[5], 0.0);
}

TEST(DirichletSolverTest, ComponentReachingOnlyBackgroundIsZero) {
  // 0(F) - 1 - 2(B) - 3 - 4: nodes 3 and 4 reach only the background seed.
  const WeightedGraph graph{.node_count = 5,
                            .edges = {{0, 1, 1.0}, {1, 2, 1.0}, {2, 3, 1.0}, {3, 4, 1.0}}};
  const std::vector<SeedLabel> seeds = {kF, kU, kB, kU, kU};
  Result<std::vector<double>> p = SolveRandomWalk(graph, seeds);
  ASSERT_TRUE(p.ok()) << p.status().ToString();
  EXPECT_NEAR((*p)[1], 0.5, 1e-12);
  EXPECT_NEAR((*p)[3], 0.0, 1e-12);
  EXPECT_NEAR((*p)[4], 0.0, 1e-12);
}

TEST(DirichletSolverTest, ParallelEdgesAddAndSelfLoopsAreIgnored) {
  // Two parallel unit edges 0-1 act as conductance 2: potential 2/3 at node 1.
  const WeightedGraph graph{.node_count = 3,
                            .edges = {{0, 1, 1.0}, {1, 0, 1.0}, {1, 1, 5.0}, {1, 2, 1.0}}};
  const std::vector<SeedLabel> seeds = {kF, kU, kB};
  Result<std::vector<double>> p = SolveRandomWalk(graph, seeds);
  ASSERT_TRUE(p.ok()) << p.status().ToString();
  EXPECT_NEAR((*p)[1], 2.0 / 3.0, 1e-12);
}

TEST(DirichletSolverTest, AllSeededNeedsNoSolve) {
  const WeightedGraph graph{.node_count = 2, .edges = {{0, 1, 1.0}}};
  const std::vector<SeedLabel> seeds = {kB, kF};
  Result<std::vector<double>> p = SolveRandomWalk(graph, seeds);
  ASSERT_TRUE(p.ok()) << p.status().ToString();
  EXPECT_EQ(*p, (std::vector<double>{0.0, 1.0}));
}

TEST(DirichletSolverTest, LatticeSolveIsSymmetric) {
  // A 40x30 grid, left column foreground, right column background: by symmetry
  // the potential depends on the column only and falls linearly.
  constexpr int kW = 40;
  constexpr int kH = 30;
  WeightedGraph graph{.node_count = kW * kH, .edges = {}};
  std::vector<SeedLabel> seeds(static_cast<std::size_t>(kW * kH), kU);
  for (int y = 0; y < kH; ++y) {
    for (int x = 0; x < kW; ++x) {
      const int v = y * kW + x;
      if (x + 1 < kW) graph.edges.push_back({v, v + 1, 1.0});
      if (y + 1 < kH) graph.edges.push_back({v, v + kW, 1.0});
    }
    seeds[y * kW] = kF;
    seeds[y * kW + kW - 1] = kB;
  }
  Result<std::vector<double>> p = SolveRandomWalk(graph, seeds);
  ASSERT_TRUE(p.ok()) << p.status().ToString();
  for (int y = 0; y < kH; ++y) {
    for (int x = 0; x < kW; ++x) {
      EXPECT_NEAR((*p)[y * kW + x], 1.0 - static_cast<double>(x) / (kW - 1), 1e-9);
    }
  }
}

TEST(DirichletSolverTest, RejectsBadInput) {
  const WeightedGraph graph{.node_count = 3, .edges = {{0, 1, 1.0}, {1, 2, 1.0}}};
  const std::vector<SeedLabel> good = {kF, kU, kB};
  ASSERT_TRUE(SolveRandomWalk(graph, good).ok());

  const std::vector<SeedLabel> short_seeds = {kF, kB};
  EXPECT_EQ(SolveRandomWalk(graph, short_seeds).status().code(), StatusCode::kInvalidArgument);
  const std::vector<SeedLabel> no_foreground = {kB, kU, kB};
  EXPECT_EQ(SolveRandomWalk(graph, no_foreground).status().code(), StatusCode::kInvalidArgument);
  const std::vector<SeedLabel> no_background = {kF, kU, kF};
  EXPECT_EQ(SolveRandomWalk(graph, no_background).status().code(), StatusCode::kInvalidArgument);
  const std::vector<SeedLabel> unseeded = {kU, kU, kU};
  EXPECT_EQ(SolveRandomWalk(graph, unseeded).status().code(), StatusCode::kInvalidArgument);

  for (const double weight : {-1.0, 0.0, std::numeric_limits<double>::quiet_NaN(),
                              std::numeric_limits<double>::infinity()}) {
    const WeightedGraph bad{.node_count = 3, .edges = {{0, 1, 1.0}, {1, 2, weight}}};
    EXPECT_EQ(SolveRandomWalk(bad, good).status().code(), StatusCode::kInvalidArgument)
        << "weight " << weight;
  }
  for (const WeightedEdge& edge : {WeightedEdge{0, 3, 1.0}, WeightedEdge{-1, 1, 1.0}}) {
    const WeightedGraph bad{.node_count = 3, .edges = {{0, 1, 1.0}, edge}};
    EXPECT_EQ(SolveRandomWalk(bad, good).status().code(), StatusCode::kInvalidArgument);
  }
}

}  // namespace
}  // namespace placerec
