// alpha-expansion side by side with a peer: the expansion of gco v3.0 (Boykov, Veksler, Zabih; Delong's adaptive
// cycles) as gco builds and solves its moves, on Kolmogorov's and Boykov's maxflow 3.0 (Debian's libmaxflow-dev,
// the max-flow gco ships; its template code is compiled into this program with the benchmarks' flags). gco itself
// is not packaged; `GcoStyleExpansion` below follows its algorithm step for step: integer costs, a move over the
// nodes not labelled alpha, a new max-flow graph per move sized for every neighbour pair, unaries of fixed
// neighbours folded in, the four-term construction of Kolmogorov and Zabih (2004) per moving pair, the move applied
// when the cut's energy is below the energy before it. Its result on tsukuba is gco's own (2710975 in 8 passes), which
// checks that it does the same work.
//
// Both sides start from every node at label 0 and run the adaptive schedule to convergence; the peer's setup
// (data-cost array, neighbour lists: what gco's setDataCost / setNeighbors do) is outside its timed loop, ours
// (start labelling and its energy) inside. Counters: energy and passes.
#include <benchmark/benchmark.h>

#define MAXFLOW_INCLUDE_TEMPLATE_IMPLEMENTATION
#include <maxflow.h>

#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "gmopt/model/parametric_model.hpp"
#include "gmopt/solvers/move_making.hpp"
#include "shared_instances.hpp"

namespace {

using gmopt::bench::potts_instance;

int as_int_cost(double c) {
  if (c != std::round(c) || std::abs(c) > 1e8) throw std::runtime_error("peer: costs must be integers, got " + std::to_string(c));
  return static_cast<int>(c);
}

/// A Potts model as gco holds it: a site x label data-cost array, a label x label smoothness array (Potts: 0 on
/// the diagonal, 1 off it) and per site its neighbours with their weights, both directions listed.
struct GcoProblem {
  int sites = 0, labels = 0;
  std::vector<int> data;                 // data[s * labels + l]
  std::vector<int> smooth;               // smooth[a * labels + b]
  std::vector<int> first;                // neighbours of s: first[s] .. first[s + 1] - 1
  std::vector<std::pair<int, int>> nbr;  // (site, weight)
};

GcoProblem gco_problem(const gmopt::PottsModel<double>& m) {
  GcoProblem p;
  p.sites = static_cast<int>(m.num_nodes());
  p.labels = static_cast<int>(m.num_labels(0));
  p.data.resize(static_cast<std::size_t>(p.sites) * static_cast<std::size_t>(p.labels));
  for (int s = 0; s < p.sites; ++s)
    for (int l = 0; l < p.labels; ++l)
      p.data[static_cast<std::size_t>(s * p.labels + l)] = as_int_cost(m.unary(static_cast<gmopt::NodeId>(s), static_cast<gmopt::Label>(l)));
  p.smooth.assign(static_cast<std::size_t>(p.labels * p.labels), 1);
  for (int l = 0; l < p.labels; ++l) p.smooth[static_cast<std::size_t>(l * p.labels + l)] = 0;
  p.first.push_back(0);
  for (int s = 0; s < p.sites; ++s) {
    for (const auto& nb : m.graph().neighbours(static_cast<gmopt::NodeId>(s)))
      p.nbr.emplace_back(static_cast<int>(nb.node), as_int_cost(m.pairwise_function(nb.edge).weight));
    p.first.push_back(static_cast<int>(p.nbr.size()));
  }
  return p;
}

/// gco's expansion on `GcoProblem`; energies in long long as gco's EnergyType, capacities in int as its
/// EnergyTermType.
class GcoStyleExpansion {
 public:
  using Graph = maxflow::Graph<int, int, long long>;

  explicit GcoStyleExpansion(const GcoProblem& p) : p_(p), lookup_(static_cast<std::size_t>(p.sites), -1) {}

  /// Adaptive cycles to convergence from every site at label 0; returns the final energy.
  long long run() {
    label_.assign(static_cast<std::size_t>(p_.sites), 0);
    label_cost_.resize(label_.size());
    for (int s = 0; s < p_.sites; ++s) label_cost_[static_cast<std::size_t>(s)] = data(s, 0);
    std::vector<int> order(static_cast<std::size_t>(p_.labels));
    for (int l = 0; l < p_.labels; ++l) order[static_cast<std::size_t>(l)] = l;
    std::vector<int> queue_sizes{p_.labels};
    passes_ = 0;
    int next = 0;
    do {
      int queue = queue_sizes.back();
      const int start = next;
      do {
        if (expand(order[static_cast<std::size_t>(next)])) ++next;  // kept for a smaller queue
        else std::swap(order[static_cast<std::size_t>(next)], order[static_cast<std::size_t>(--queue)]);
      } while (next < queue);
      if (next == start) {  // no move gained: back to the enclosing queue's unchecked labels
        next = queue_sizes.back();
        queue_sizes.pop_back();
      } else if (queue < queue_sizes.back() / 2) {  // few gained: focus on them
        next = 0;
        queue_sizes.push_back(queue);
      } else {
        next = 0;
      }
      ++passes_;
    } while (!queue_sizes.empty());
    return energy();
  }

  int passes() const { return passes_; }

  long long energy() const {
    long long e = 0;
    for (int s = 0; s < p_.sites; ++s) {
      e += data(s, label_[static_cast<std::size_t>(s)]);
      for (int k = p_.first[static_cast<std::size_t>(s)]; k < p_.first[static_cast<std::size_t>(s) + 1]; ++k) {
        const auto [n, w] = p_.nbr[static_cast<std::size_t>(k)];
        if (n < s) e += static_cast<long long>(w) * smooth(label_[static_cast<std::size_t>(s)], label_[static_cast<std::size_t>(n)]);
      }
    }
    return e;
  }

 private:
  int data(int s, int l) const { return p_.data[static_cast<std::size_t>(s * p_.labels + l)]; }
  int smooth(int a, int b) const { return p_.smooth[static_cast<std::size_t>(a * p_.labels + b)]; }

  // Binary variable x = 0: take alpha, x = 1: keep the label (gco's convention: source side is 0).
  void add_term1(Graph& g, int x, int e0, int e1) {
    g.add_tweights(x, e1, e0);
    before_ += e1;
  }
  void add_term2(Graph& g, int x, int y, int a, int b, int c, int d) {
    before_ += d;
    if (a + d > b + c) throw std::runtime_error("peer: the smoothness term is not a metric");
    // E(x, y) = a + (c - a) x + (d - c) y + (b + c - a - d) (1 - x) y, the last part one arc.
    g.add_tweights(x, d, a);
    b -= a;
    c -= d;
    if (b < 0) {
      g.add_tweights(x, 0, b);
      g.add_tweights(y, 0, -b);
      g.add_edge(x, y, 0, b + c);
    } else if (c < 0) {
      g.add_tweights(x, 0, -c);
      g.add_tweights(y, 0, c);
      g.add_edge(x, y, b + c, 0);
    } else {
      g.add_edge(x, y, b, c);
    }
  }

  bool expand(int alpha) {
    active_.clear();
    for (int s = 0; s < p_.sites; ++s)
      if (label_[static_cast<std::size_t>(s)] != alpha) active_.push_back(s);
    const int size = static_cast<int>(active_.size());
    if (size == 0) return false;
    for (int i = 0; i < size; ++i) lookup_[static_cast<std::size_t>(active_[static_cast<std::size_t>(i)])] = i;
    Graph g(size, static_cast<int>(p_.nbr.size()));  // a new graph per move, sized as gco sizes it
    g.add_node(size);
    before_ = 0;
    for (int i = 0; i < size; ++i) {
      const int s = active_[static_cast<std::size_t>(i)];
      add_term1(g, i, data(s, alpha), label_cost_[static_cast<std::size_t>(s)]);
    }
    for (int i = size - 1; i >= 0; --i) {
      const int s = active_[static_cast<std::size_t>(i)];
      const int ls = label_[static_cast<std::size_t>(s)];
      for (int k = p_.first[static_cast<std::size_t>(s)]; k < p_.first[static_cast<std::size_t>(s) + 1]; ++k) {
        const auto [n, w] = p_.nbr[static_cast<std::size_t>(k)];
        const int ln = label_[static_cast<std::size_t>(n)];
        const int j = lookup_[static_cast<std::size_t>(n)];
        if (j == -1) add_term1(g, i, smooth(alpha, ln) * w, smooth(ls, ln) * w);
        else if (n < s)
          add_term2(g, i, j, smooth(alpha, alpha) * w, smooth(alpha, ln) * w, smooth(ls, alpha) * w, smooth(ls, ln) * w);
      }
    }
    const long long after = g.maxflow();
    const bool gain = after < before_;
    if (gain)
      for (int i = 0; i < size; ++i)
        if (g.what_segment(i) == Graph::SOURCE) {
          const int s = active_[static_cast<std::size_t>(i)];
          label_[static_cast<std::size_t>(s)] = alpha;
          label_cost_[static_cast<std::size_t>(s)] = data(s, alpha);
        }
    for (int i = 0; i < size; ++i) lookup_[static_cast<std::size_t>(active_[static_cast<std::size_t>(i)])] = -1;
    return gain;
  }

  const GcoProblem& p_;
  std::vector<int> label_, label_cost_, active_, lookup_;
  long long before_ = 0;
  int passes_ = 0;
};

/// Argument 0: gmopt's alpha_expansion (adaptive cycles, the default); 1: the gco-style peer.
void expansion_side_by_side(benchmark::State& state, const std::string& rel) {
  const auto& m = potts_instance(rel);
  if (state.range(0) == 0) {
    gmopt::MoveResult<double> r;
    for (auto _ : state) {
      r = gmopt::alpha_expansion(m);
      benchmark::DoNotOptimize(r.energy);
    }
    state.counters["energy"] = r.energy;
    state.counters["cycles"] = static_cast<double>(r.iterations);
    return;
  }
  const GcoProblem p = gco_problem(m);  // gco's setDataCost / setNeighbors: not timed
  GcoStyleExpansion peer(p);
  long long e = 0;
  for (auto _ : state) {
    e = peer.run();
    benchmark::DoNotOptimize(e);
  }
  state.counters["energy"] = static_cast<double>(e);
  state.counters["cycles"] = peer.passes();
}

}  // namespace

// Run with --benchmark_repetitions=N --benchmark_enable_random_interleaving=true so that the two sides alternate
// and a drift of the machine's speed falls on both. (tsukuba's costs are integers, as gco needs them.)
BENCHMARK_CAPTURE(expansion_side_by_side, tsukuba, std::string("converted/tsukuba.LG.gz"))
    ->DenseRange(0, 1)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);

BENCHMARK_MAIN();
