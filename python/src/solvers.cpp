// The solvers as functions with keyword arguments, each returning a gmopt.Result. The GIL is released while a
// solver runs; a progress callback takes it back for its call (and may stop TRW-S or the move solvers by
// returning False).

#include <pybind11/stl.h>

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "py_model.hpp"

namespace gmopt::python {

namespace {

/// What every solver returns, with the fields that only some solvers fill left at their empty values.
struct PyResult {
  std::string solver;
  Labeling labeling;
  double energy = infinity<double>();
  double lower_bound = -infinity<double>();
  bool has_lower_bound = false;
  double bound_margin = 0;
  bool precision_limited = false;
  bool repaired = false;
  std::size_t iterations = 0;
  std::string status = "not_run";
  double time_s = 0, setup_s = 0;
  std::vector<std::int8_t> partial;  ///< QPBO: 0, 1 or -1 (unlabelled) per node
  bool has_partial = false;
  std::size_t labeled = 0;
  std::size_t moves = 0;
  std::vector<py::dict> history;     ///< filled with the GIL held, after the solver
};

template <class R>
PyResult common(const char* solver, const R& r) {
  PyResult p;
  p.solver = solver;
  p.labeling = r.labeling;
  p.energy = static_cast<double>(r.energy);
  p.lower_bound = static_cast<double>(r.lower_bound);
  p.has_lower_bound = r.has_lower_bound;
  p.bound_margin = r.bound_margin;
  p.precision_limited = r.precision_limited;
  p.repaired = r.repaired;
  p.iterations = r.iterations;
  p.status = to_string(r.status);
  p.time_s = r.time_s;
  return p;
}

/// The Python callable behind a progress callback; called with the GIL taken back. None or a true value goes on.
struct Callback {
  py::object fn;
  bool operator()(const py::dict& d) const {
    const py::object r = fn(d);
    return r.is_none() || r.cast<bool>();
  }
};

py::dict as_dict(const TrwsProgress& s) {
  py::dict d;
  d["iteration"] = s.iteration;
  d["lower_bound"] = s.lower_bound;
  d["energy"] = s.energy;
  d["best_energy"] = s.best_energy;
  d["time_s"] = s.time_s;
  return d;
}

/// A move solver's progress or history record (MoveProgress, MoveCycle: the same fields).
template <class Cycle>
py::dict cycle_dict(const Cycle& s) {
  py::dict d;
  d["cycle"] = s.cycle;
  d["energy"] = s.energy;
  d["time_s"] = s.time_s;
  return d;
}
py::dict as_dict(const MoveProgress& s) { return cycle_dict(s); }

/// The library's progress callback: calls `cb` with the GIL taken back; empty when there is no callable.
template <class Progress>
std::function<bool(const Progress&)> progress_with_gil(const Callback& cb) {
  if (cb.fn.is_none()) return {};
  return [&cb](const Progress& s) {
    py::gil_scoped_acquire gil;
    return cb(as_dict(s));
  };
}

template <class Fn>
decltype(auto) without_gil(Fn&& fn) {
  py::gil_scoped_release release;
  return fn();
}

double seconds(const py::object& x) { return x.is_none() ? infinity<double>() : x.cast<double>(); }

PyResult run_trws(const PyModel& pm, std::size_t max_iterations, double bound_tolerance, double optimality_tolerance,
                  const py::object& time_limit, const py::object& order, std::size_t extract_every,
                  const std::string& messages, const py::object& progress, bool keep_history) {
  TrwsParams p;
  p.max_iterations = max_iterations;
  p.bound_tolerance = bound_tolerance;
  p.optimality_tolerance = optimality_tolerance;
  p.time_limit_s = seconds(time_limit);
  p.extract_every = extract_every;
  p.keep_history = keep_history;
  if (!order.is_none()) {
    const std::size_t n = pm.num_nodes();
    p.order = indices_below(order, "order", n);  // a permutation: trws() checks the rest
    if (p.order.size() != n) throw py::value_error("order: expected a permutation of the " + std::to_string(n) + " nodes");
  }
  const Callback cb{progress};
  p.progress = progress_with_gil<TrwsProgress>(cb);
  if (messages != "double" && messages != "float")
    throw py::value_error("messages: expected 'double' or 'float', got '" + messages + "'");
  std::vector<TrwsIteration> history;
  PyResult out = without_gil([&] {
    return pm.visit([&](const auto& m) {
      auto r = messages == "float" ? trws<float>(m, p) : trws<double>(m, p);
      PyResult o = common("trws", r);
      o.setup_s = r.setup_time_s;
      history = std::move(r.history);
      return o;
    });
  });
  for (const TrwsIteration& it : history) {
    py::dict d;
    d["iteration"] = it.iteration;
    d["lower_bound"] = it.lower_bound;
    d["energy"] = it.energy;
    d["time_s"] = it.time_s;
    out.history.push_back(std::move(d));  // (no best_energy: TrwsIteration records the extracted one only)
  }
  return out;
}

QpboParams qpbo_params(const std::string& persistency, bool probe, double probe_time_limit, std::size_t improve_rounds,
                       unsigned seed, const py::object& time_limit) {
  QpboParams p;
  if (persistency == "weak") p.persistency = Persistency::weak;
  else if (persistency == "strong") p.persistency = Persistency::strong;
  else throw py::value_error("persistency: expected 'weak' or 'strong', got '" + persistency + "'");
  p.probe = probe;
  p.probe_time_limit_s = probe_time_limit;
  p.improve_rounds = improve_rounds;
  p.seed = seed;
  p.time_limit_s = seconds(time_limit);
  return p;
}

PyResult run_qpbo(const PyModel& pm, const std::string& persistency, bool probe, double probe_time_limit,
                  std::size_t improve_rounds, unsigned seed, const py::object& time_limit) {
  const QpboParams p = qpbo_params(persistency, probe, probe_time_limit, improve_rounds, seed, time_limit);
  return without_gil([&] {
    return pm.visit([&](const auto& m) {
      const auto r = qpbo(m, p);
      PyResult o = common(probe ? "qpbo-p" : improve_rounds > 0 ? "qpbo-i" : "qpbo", r);
      o.setup_s = r.time_s - r.solve_time_s;
      o.has_partial = true;
      o.labeled = r.labeled;
      o.partial.resize(r.partial.size());
      for (std::size_t u = 0; u < r.partial.size(); ++u)
        o.partial[u] = r.partial[u] == PartialLabel::unlabeled ? -1 : static_cast<std::int8_t>(r.partial[u]);
      return o;
    });
  });
}

/// MoveParams from keyword arguments, shared by expansion and swap.
MoveParams move_params(const PyModel& pm, std::size_t max_cycles, const py::object& time_limit,
                       const py::object& label_order, const py::object& initial, const Callback& cb) {
  MoveParams p;
  p.max_cycles = max_cycles;
  p.time_limit_s = seconds(time_limit);
  if (!label_order.is_none()) p.label_order = indices_below(label_order, "label_order", pm.max_labels());
  if (!initial.is_none()) p.initial = labeling_from(pm, initial, "initial");
  p.progress = progress_with_gil<MoveProgress>(cb);
  return p;
}

template <class R>
void add_move_history(PyResult& out, const R& r) {
  out.moves = r.moves;
  out.setup_s = r.setup_time_s;
}

void move_history_to_python(PyResult& out, const std::vector<MoveCycle>& h) {
  for (const MoveCycle& c : h) out.history.push_back(cycle_dict(c));
}

template <class Solve>
PyResult run_moves(const char* name, const PyModel& pm, Solve&& solve) {
  std::vector<MoveCycle> history;
  PyResult out = without_gil([&] {
    return pm.visit([&](const auto& m) {
      auto r = solve(m);
      PyResult o = common(name, r);
      add_move_history(o, r);
      history = std::move(r.history);
      return o;
    });
  });
  move_history_to_python(out, history);
  return out;
}

PyResult run_expansion(const PyModel& pm, std::size_t max_cycles, const py::object& time_limit,
                       const py::object& label_order, const py::object& initial, bool adaptive_cycles,
                       const py::object& progress) {
  const Callback cb{progress};
  MoveParams p = move_params(pm, max_cycles, time_limit, label_order, initial, cb);
  p.adaptive_cycles = adaptive_cycles;
  return run_moves("expansion", pm, [&](const auto& m) { return alpha_expansion(m, p); });
}

PyResult run_swap(const PyModel& pm, std::size_t max_cycles, const py::object& time_limit,
                  const py::object& label_order, const py::object& initial, const py::object& progress) {
  const Callback cb{progress};
  const MoveParams p = move_params(pm, max_cycles, time_limit, label_order, initial, cb);
  return run_moves("swap", pm, [&](const auto& m) { return alpha_beta_swap(m, p); });
}

PyResult run_fusion(const PyModel& pm, std::size_t max_rounds, const py::object& time_limit, bool alpha_proposals,
                    std::size_t random_proposals, std::size_t trws_iterations, unsigned seed, std::size_t improve_rounds,
                    bool probe, const py::object& initial, const py::object& propose, const py::object& progress) {
  FusionParams p;
  p.max_rounds = max_rounds;
  p.time_limit_s = seconds(time_limit);
  p.alpha_proposals = alpha_proposals;
  p.random_proposals = random_proposals;
  p.trws_iterations = trws_iterations;
  p.seed = seed;
  p.qpbo.improve_rounds = improve_rounds;
  p.qpbo.probe = probe;
  if (!initial.is_none()) p.initial = labeling_from(pm, initial, "initial");
  const Callback cb{progress};
  p.progress = progress_with_gil<MoveProgress>(cb);
  if (!propose.is_none()) {
    // propose(round, x) returns a proposal (an array of N labels) or None when it has no more.
    p.propose = [&propose, &pm](std::size_t round, const Labeling& x, Labeling& y) {
      py::gil_scoped_acquire gil;
      const py::object r = propose(round, labeling_to_numpy(x));
      if (r.is_none()) return false;
      y = labeling_from(pm, r, "proposal");
      return true;
    };
  }
  return run_moves("fusion", pm, [&](const auto& m) { return fusion_moves(m, p); });
}

PyResult run_icm(const PyModel& pm, std::size_t max_iterations, const py::object& time_limit,
                 const py::object& initial) {
  IcmParams p;
  p.max_iterations = max_iterations;
  p.time_limit_s = seconds(time_limit);
  if (!initial.is_none()) p.initial = labeling_from(pm, initial, "initial");
  return without_gil([&] { return pm.visit([&](const auto& m) { return common("icm", icm(m, p)); }); });
}

PyResult run_exhaustive(const PyModel& pm, std::uint64_t max_states) {
  ExhaustiveParams p;
  p.max_states = max_states;
  return without_gil([&] { return pm.visit([&](const auto& m) { return common("exhaustive", exhaustive_search(m, p)); }); });
}

}  // namespace

void bind_solvers(py::module_& m) {
  py::class_<PyResult>(m, "Result", "What a solver returns.")
      .def_readonly("solver", &PyResult::solver, "Which solver made it.")
      .def_property_readonly(
          "labeling", [](const PyResult& r) { return labeling_to_numpy(r.labeling); },
          "The best labelling found, (N,) int32.")
      .def_readonly("energy", &PyResult::energy, "Its exact energy (+inf: no finite labelling found).")
      .def_readonly("lower_bound", &PyResult::lower_bound,
                    "A proven lower bound on the optimum (-inf where the solver has none).")
      .def_readonly("has_lower_bound", &PyResult::has_lower_bound, "False for solvers that compute no bound.")
      .def_readonly("bound_margin", &PyResult::bound_margin,
                    "Subtracted from the computed bound for its rounding, so that it stays a bound.")
      .def_readonly("precision_limited", &PyResult::precision_limited,
                    "Rounding may exceed the small costs (hard constraints written as huge finite costs): the "
                    "bound is weak and QPBO's persistencies are not guaranteed.")
      .def_readonly("repaired", &PyResult::repaired,
                    "The solver ended on a +inf labelling and the feasibility repair made it finite.")
      .def_readonly("iterations", &PyResult::iterations,
                    "TRW-S iterations, move cycles or fusion rounds, ICM sweeps, QPBO's max-flow solves.")
      .def_readonly("status", &PyResult::status,
                    "'optimal', 'converged', 'iteration_limit', 'time_limit', 'stopped_by_callback', 'infeasible' "
                    "or 'no_finite_labeling'.")
      .def_readonly("time_s", &PyResult::time_s, "Wall time of the solver itself (setup_s + solve_s).")
      .def_readonly("setup_s", &PyResult::setup_s, "Of time_s, building the solver's structures.")
      .def_property_readonly(
          "solve_s", [](const PyResult& r) { return r.time_s - r.setup_s; }, "Of time_s, the solve itself.")
      .def_property_readonly(
          "partial",
          [](const PyResult& r) -> py::object {
            if (!r.has_partial) return py::none();
            py::array_t<std::int8_t> a(static_cast<py::ssize_t>(r.partial.size()), r.partial.data());
            return std::move(a);
          },
          "QPBO: the persistent labels, (N,) int8 with -1 for unlabelled nodes; None for other solvers.")
      .def_readonly("labeled", &PyResult::labeled, "QPBO: nodes with a persistent label.")
      .def_readonly("moves", &PyResult::moves, "Move solvers: moves applied.")
      .def_readonly("history", &PyResult::history,
                    "TRW-S: a dict per iteration (iteration, lower_bound, energy, time_s); move solvers: per cycle "
                    "(cycle, energy, time_s).")
      .def("__repr__", [](const PyResult& r) {
        return "<gmopt.Result " + r.solver + ": energy " + std::to_string(r.energy) +
               (r.has_lower_bound ? ", bound " + std::to_string(r.lower_bound) : std::string()) + ", " + r.status +
               ">";
      });

  const auto inf = py::none();
  m.def("trws", &run_trws, py::arg("model"), py::kw_only(), py::arg("max_iterations") = 100,
        py::arg("bound_tolerance") = 1e-9, py::arg("optimality_tolerance") = 1e-9, py::arg("time_limit") = inf,
        py::arg("order") = py::none(), py::arg("extract_every") = 1, py::arg("messages") = "double",
        py::arg("progress") = py::none(), py::arg("keep_history") = true,
        R"doc(Sequential tree-reweighted message passing (Kolmogorov 2006) with its lower bound.

max_iterations; bound_tolerance: stop when an iteration raises the bound by at most this (negative: never);
optimality_tolerance: stop when energy - bound <= it * max(1, |energy|); time_limit (seconds, None: none);
order: the nodes' visiting order (a permutation); extract_every: extract a labelling after every n-th iteration
(0: only after the last); messages: 'double' or 'float'; progress(dict) after every iteration, return False to
stop; keep_history.)doc");
  m.def("qpbo", &run_qpbo, py::arg("model"), py::kw_only(), py::arg("persistency") = "weak",
        py::arg("probe") = false, py::arg("probe_time_limit") = 10.0, py::arg("improve_rounds") = 0,
        py::arg("seed") = 1, py::arg("time_limit") = inf,
        R"doc(QPBO, the roof dual of a binary model (every node two labels), with its persistent labels in
`partial` (-1: unlabelled). improve_rounds > 0: QPBO-I completes the labelling; probe: QPBO-P.)doc");
  m.def("alpha_expansion", &run_expansion, py::arg("model"), py::kw_only(), py::arg("max_cycles") = 100,
        py::arg("time_limit") = inf, py::arg("label_order") = py::none(), py::arg("initial") = py::none(),
        py::arg("adaptive_cycles") = true, py::arg("progress") = py::none(),
        R"doc(Alpha-expansion (Boykov, Veksler, Zabih 2001); pairwise terms must be metric (ValueError naming the
edge otherwise: use fusion_moves). Starts at label 0 unless `initial` is given; adaptive_cycles: gco v3's
schedule.)doc");
  m.def("alpha_beta_swap", &run_swap, py::arg("model"), py::kw_only(), py::arg("max_cycles") = 100,
        py::arg("time_limit") = inf, py::arg("label_order") = py::none(), py::arg("initial") = py::none(),
        py::arg("progress") = py::none(),
        "Alpha-beta swap; pairwise terms must be semimetric (ValueError otherwise).");
  m.def("fusion_moves", &run_fusion, py::arg("model"), py::kw_only(), py::arg("max_rounds") = 20,
        py::arg("time_limit") = inf, py::arg("alpha_proposals") = true, py::arg("random_proposals") = 0,
        py::arg("trws_iterations") = 0, py::arg("seed") = 1, py::arg("improve_rounds") = 0, py::arg("probe") = false,
        py::arg("initial") = py::none(), py::arg("propose") = py::none(), py::arg("progress") = py::none(),
        R"doc(Fusion moves (Lempitsky et al. 2010) through QPBO, for any energy; the energy never rises.
Proposals per round: alpha-constant ones, random_proposals random ones, a TRW-S labelling after trws_iterations
(once, first), and propose(round, x) -> an (N,) label array or None when it has no more (rounds count from 1).)doc");
  m.def("icm", &run_icm, py::arg("model"), py::kw_only(), py::arg("max_iterations") = 1000,
        py::arg("time_limit") = inf, py::arg("initial") = py::none(),
        "Iterated conditional modes: a local optimum, no bound.");
  m.def("exhaustive_search", &run_exhaustive, py::arg("model"), py::kw_only(), py::arg("max_states") = 1ull << 26,
        "The exact optimum by enumeration, summed exactly (ValueError beyond max_states labellings).");
}

}  // namespace gmopt::python
