// property_check: every solver on many random small models against the exact optimum, with the counts printed.
//
//   property_check [--models N] [--seed S]
//
// Solvers: TRW-S (double and float messages), ICM, fusion moves (alpha proposals, one TRW-S proposal), and on binary
// models QPBO, QPBO-I and QPBO-P; alpha-expansion and alpha-beta swap wherever they accept the model (they reject
// a pairwise term that is not a metric / semimetric, which is counted; on Potts and truncated linear models without
// hard constraints a rejection is a failure).
//
// Models: chains, trees, cycles, grids, complete and random sparse graphs of 3 to 9 nodes (at most 4096
// labellings), 2 to 4 labels (every other model binary, so QPBO runs on it), random tables, Potts and truncated
// linear costs; hard constraints absent, +inf, or written as 1e20 or 1e9, on a fifth of the entries.
// The reference is exhaustive search with exact sums; the tests check it on hand-made cases.
//
// Checked for every result: the reported energy is the labelling's exact energy; bound <= optimum <= energy; a
// status optimal has the optimum's energy; infeasible only when no finite labelling exists; a finite labelling is
// found whenever one exists; QPBO's labelled nodes agree with some optimum (where precision_limited is not set;
// with it the persistencies are not guaranteed and are counted apart). Columns: runs, rejected (expansion / swap
// refused a term that is not a metric / semimetric), precision_limited, repaired, then the failures of each check
// (errors include a metric model rejected). Exit status 1 if any check fails.

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "gmopt/gmopt.hpp"
#include "support/persistency.hpp"
#include "support/random_models.hpp"

namespace {

using gmopt::SolverStatus;
using Model = gmopt::TableModel<double>;

struct Counts {
  std::size_t runs = 0, precision_limited = 0, repaired = 0, rejected = 0;
  std::size_t energy_mismatch = 0, bound_above_optimum = 0, energy_below_optimum = 0, false_optimal = 0,
              false_infeasible = 0, missed_finite = 0, persistency = 0, persistency_limited = 0, errors = 0,
              wrongly_rejected = 0;
  std::size_t failures() const {
    return energy_mismatch + bound_above_optimum + energy_below_optimum + false_optimal + false_infeasible +
           missed_finite + persistency + errors + wrongly_rejected;
  }
};

struct Reference {
  double optimum;
  std::vector<gmopt::Labeling> optima;  // filled for binary models (persistency checks)
};

template <class R>
void check(Counts& c, const Model& m, const Reference& ref, const R& r) {
  ++c.runs;
  c.precision_limited += r.precision_limited;
  c.repaired += r.repaired;
  const double e = gmopt::energy(m, r.labeling);
  if (!(e == r.energy || (std::isinf(e) && std::isinf(r.energy)))) ++c.energy_mismatch;
  if (r.has_lower_bound && r.lower_bound > ref.optimum) ++c.bound_above_optimum;
  if (r.energy < ref.optimum) ++c.energy_below_optimum;
  const double tol = 1e-9 * std::max(1.0, std::isfinite(ref.optimum) ? std::abs(ref.optimum) : 0.0);
  if (r.status == SolverStatus::optimal && !(r.energy - ref.optimum <= tol)) ++c.false_optimal;
  if (r.status == SolverStatus::infeasible && std::isfinite(ref.optimum)) ++c.false_infeasible;
  if (std::isinf(r.energy) && std::isfinite(ref.optimum)) ++c.missed_finite;
}

void check_partial(Counts& c, const Reference& ref, const gmopt::QpboResult<double>& r) {
  if (ref.optima.empty()) return;  // infeasible: every labelling is optimal
  if (gmopt::test::partially_optimal(ref.optima, r.partial)) return;
  if (r.precision_limited) ++c.persistency_limited;
  else ++c.persistency;
  if (std::getenv("PROPERTY_CHECK_VERBOSE")) std::fprintf(stderr, "persistency: margin %g energy %g opt %g\n", r.bound_margin, r.energy, ref.optimum);
}

gmopt::test::RandomModelSpec draw_spec(std::size_t i, std::mt19937& rng) {
  using gmopt::test::Costs;
  using gmopt::test::Shape;
  gmopt::test::RandomModelSpec spec;
  spec.shape = static_cast<Shape>(i % 6);
  const bool binary = i % 2 == 0;
  spec.min_labels = 2;
  spec.max_labels = binary ? 2 : std::uniform_int_distribution<gmopt::Label>(3, 4)(rng);
  const std::size_t max_nodes = binary ? 9 : (spec.max_labels == 3 ? 7 : 6);
  spec.nodes = std::uniform_int_distribution<std::size_t>(3, max_nodes)(rng);
  if (spec.shape == Shape::complete) spec.nodes = std::min<std::size_t>(spec.nodes, 6);
  spec.costs = static_cast<Costs>(std::uniform_int_distribution<int>(0, 2)(rng));
  if (i % 5 == 4) spec.costs = Costs::mixed;
  static const double hard[4] = {0, std::numeric_limits<double>::infinity(), 1e20, 1e9};
  const int h = static_cast<int>((i / 6) % 4);
  spec.infinite_fraction = h == 0 ? 0.0 : 0.2;
  spec.hard_cost = h == 0 ? std::numeric_limits<double>::infinity() : hard[h];
  return spec;
}

void print_row(const char* name, const Counts& c) {
  std::printf("%-10s %7zu %8zu %8zu %8zu %7zu %7zu %7zu %8zu %8zu %7zu %7zu %8zu %7zu %7zu\n", name, c.runs,
              c.rejected, c.precision_limited, c.repaired, c.energy_mismatch, c.bound_above_optimum,
              c.energy_below_optimum, c.false_optimal, c.false_infeasible, c.missed_finite, c.persistency,
              c.persistency_limited, c.errors + c.wrongly_rejected, c.failures());
}

}  // namespace

int main(int argc, char** argv) {
  std::size_t models = 2000;
  unsigned seed = 1;
  for (int a = 1; a < argc; ++a) {
    const std::string arg = argv[a];
    if ((arg == "--models" || arg == "--seed") && a + 1 < argc) {
      const unsigned long v = std::strtoul(argv[++a], nullptr, 10);
      if (arg == "--models") models = v;
      else seed = static_cast<unsigned>(v);
    } else {
      std::fprintf(stderr, "usage: property_check [--models N] [--seed S]\n");
      return 2;
    }
  }
  std::mt19937 rng(seed);
  std::map<std::string, Counts> counts;
  const char* order[] = {"trws", "trws-float", "icm", "fusion", "expansion", "swap", "qpbo", "qpbo-i", "qpbo-p"};
  std::size_t feasible = 0, infeasible = 0;
  for (std::size_t i = 0; i < models; ++i) {
    const auto spec = draw_spec(i, rng);
    const Model m = gmopt::test::random_model(spec, rng);
    const bool binary = m.max_labels() == 2;
    Reference ref;
    ref.optimum = gmopt::exhaustive_search(m).energy;
    if (binary) ref.optima = gmopt::all_optima(m);
    (std::isfinite(ref.optimum) ? feasible : infeasible) += 1;
    auto run = [&](const char* name, auto&& solve) {
      try {
        solve(counts[name]);
      } catch (const std::exception& e) {
        ++counts[name].errors;
        std::fprintf(stderr, "model %zu, %s: %s\n", i, name, e.what());
      }
    };
    gmopt::TrwsParams tp;
    tp.max_iterations = 50;
    run("trws", [&](Counts& c) { check(c, m, ref, gmopt::trws(m, tp)); });
    run("trws-float", [&](Counts& c) { check(c, m, ref, gmopt::trws<float>(m, tp)); });
    run("icm", [&](Counts& c) { check(c, m, ref, gmopt::icm(m)); });
    run("fusion", [&](Counts& c) {
      gmopt::FusionParams fp;
      fp.trws_iterations = 5;
      check(c, m, ref, gmopt::fusion_moves(m, fp));
    });
    // Potts and truncated linear terms without hard constraints are metric: expansion and swap must accept them.
    const bool metric = (spec.costs == gmopt::test::Costs::potts || spec.costs == gmopt::test::Costs::truncated_linear) &&
                        spec.infinite_fraction == 0;
    auto run_move = [&](const char* name, auto&& solve) {
      run(name, [&](Counts& c) {
        try {
          check(c, m, ref, solve());
        } catch (const gmopt::ModelError& e) {
          ++(metric ? c.wrongly_rejected : c.rejected);
          if (metric) std::fprintf(stderr, "model %zu, %s rejected a metric model: %s\n", i, name, e.what());
        }
      });
    };
    run_move("expansion", [&] { return gmopt::alpha_expansion(m); });
    run_move("swap", [&] { return gmopt::alpha_beta_swap(m); });
    if (!binary) continue;
    run("qpbo", [&](Counts& c) {
      const auto r = gmopt::qpbo(m);
      check(c, m, ref, r);
      check_partial(c, ref, r);
    });
    run("qpbo-i", [&](Counts& c) {
      gmopt::QpboParams qp;
      qp.improve_rounds = 4;
      const auto r = gmopt::qpbo(m, qp);
      check(c, m, ref, r);
      check_partial(c, ref, r);
    });
    run("qpbo-p", [&](Counts& c) {
      gmopt::QpboParams qp;
      qp.probe = true;
      const auto r = gmopt::qpbo(m, qp);
      check(c, m, ref, r);
      check_partial(c, ref, r);
    });
  }
  std::printf("%zu models (seed %u): %zu with a finite optimum, %zu infeasible\n", models, seed, feasible, infeasible);
  std::printf("%-10s %7s %8s %8s %8s %7s %7s %7s %8s %8s %7s %7s %8s %7s %7s\n", "solver", "runs", "rejected",
              "limited", "repaired", "E!=E(x)", "lb>opt", "E<opt", "falseOpt", "falseInf", "missed", "persist",
              "pers-lim", "errors", "FAILED");
  std::size_t failures = 0;
  for (const char* name : order) {
    print_row(name, counts[name]);
    failures += counts[name].failures();
  }
  std::printf("%s\n", failures == 0 ? "all checks hold" : "CHECKS FAILED");
  return failures == 0 ? 0 : 1;
}
