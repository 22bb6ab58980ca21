// The subproblem driver of Michel et al. 2017 (Sec. 4.4-4.5) on a fully connected binary model: its normal form,
// candidate sets from first-stage components, one QPBO per candidate submodel, lifted partial labellings.

#include <pybind11/stl.h>

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "py_model.hpp"

namespace gmopt::python {

namespace {

struct PySubproblem {
  std::size_t candidate = 0;
  std::vector<NodeId> nodes;
  std::vector<std::size_t> components;
  std::size_t submodel_nodes = 0;
  std::vector<std::int8_t> partial;
  Labeling labeling;
  std::size_t labeled = 0, labeled_ones = 0;
  double lower_bound = 0, time_s = 0;
};

/// theta_uv(a, b) for u < v of a fully connected binary model, 4 values per pair, row-major over the pairs.
class DensePairs {
 public:
  explicit DensePairs(std::size_t n) : n_(n), values_(n * (n - 1) / 2 * 4, 0.0) {}
  double* at(std::size_t u, std::size_t v) { return values_.data() + 4 * index(u, v); }
  double operator()(NodeId u, NodeId v, Label a, Label b) const { return values_[4 * index(u, v) + 2 * a + b]; }

 private:
  std::size_t index(std::size_t u, std::size_t v) const { return u * n_ - u * (u + 1) / 2 + (v - u - 1); }
  std::size_t n_;
  std::vector<double> values_;
};

DensePairs pairs_from(const py::object& pairwise, std::size_t n) {
  DensePairs out(n);
  auto store = [&](std::size_t u, std::size_t v, const py::handle& t, const std::string& what) {
    const auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(t);
    if (!a || a.ndim() != 2 || a.shape(0) != 2 || a.shape(1) != 2)
      throw py::value_error(what + ": expected a 2 x 2 table");
    std::copy(a.data(), a.data() + 4, out.at(u, v));
  };
  if (PyCallable_Check(pairwise.ptr())) {
    for (std::size_t u = 0; u < n; ++u)
      for (std::size_t v = u + 1; v < n; ++v)
        store(u, v, pairwise(u, v), "pairwise(" + std::to_string(u) + ", " + std::to_string(v) + ")");
    return out;
  }
  const auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(pairwise);
  if (!a || a.ndim() != 4 || static_cast<std::size_t>(a.shape(0)) != n || static_cast<std::size_t>(a.shape(1)) != n ||
      a.shape(2) != 2 || a.shape(3) != 2)
    throw py::value_error("pairwise: expected an (N, N, 2, 2) array or a callable pairwise(u, v) -> 2 x 2 table, N = " +
                          std::to_string(n));
  for (std::size_t u = 0; u < n; ++u)
    for (std::size_t v = u + 1; v < n; ++v) std::copy(a.data(u, v, 0, 0), a.data(u, v, 0, 0) + 4, out.at(u, v));
  return out;
}

std::vector<PySubproblem> solve(const py::object& unaries, const py::object& pairwise,
                                const std::vector<std::vector<NodeId>>& components, const std::string& rule,
                                std::size_t min_component, std::size_t improve_rounds) {
  const auto un = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(unaries);
  if (!un || un.ndim() != 2 || un.shape(1) != 2 || un.shape(0) < 1)
    throw py::value_error("unaries: expected shape (N, 2) of a binary model");
  const auto n = static_cast<std::size_t>(un.shape(0));
  CandidateRule r;
  if (rule == "paper") r = CandidateRule::paper;
  else if (rule == "guaranteed") r = CandidateRule::guaranteed;
  else throw py::value_error("rule: expected 'paper' or 'guaranteed', got '" + rule + "'");
  std::vector<char> seen(n, 0);
  for (std::size_t c = 0; c < components.size(); ++c)
    for (NodeId u : components[c]) {
      if (u >= n) throw py::value_error("components[" + std::to_string(c) + "]: node " + std::to_string(u) + " >= N");
      if (seen[u]++) throw py::value_error("node " + std::to_string(u) + " is in more than one component");
    }
  const DensePairs pairs = pairs_from(pairwise, n);
  std::vector<double> unary(un.data(), un.data() + 2 * n);
  for (std::size_t i = 0; i < unary.size(); ++i)
    if (!is_valid_cost(unary[i])) throw py::value_error("unaries: NaN and -inf are not costs");
  QpboParams qp;
  qp.improve_rounds = improve_rounds;
  std::vector<PySubproblem> out;
  py::gil_scoped_release release;
  const auto model = make_functor_model(
      CompleteGraph(n), std::vector<Label>(n, 2), [&](NodeId u, Label l) { return unary[2 * u + l]; },
      [&](NodeId u, NodeId v, Label a, Label b) { return pairs(u, v, a, b); });
  const NormalFormView<decltype(model)> normal(model);
  // Proposition 2: two nodes can both be inliers only where the normal form's theta(1, 1) is finite, which (the
  // other three entries being finite, or the normal form would not exist) is where theta_uv(1, 1) is.
  auto compatible = [&](NodeId u, NodeId v) { return std::isfinite(pairs(std::min(u, v), std::max(u, v), 1, 1)); };
  const auto sets = candidate_sets(components, compatible, r, min_component);
  const auto solved = solve_candidate_submodels(normal, sets, qp);
  for (std::size_t i = 0; i < solved.size(); ++i) {
    const SubproblemLabeling& s = solved[i];
    PySubproblem p;
    p.candidate = s.candidate;
    p.nodes = sets[s.candidate].nodes;
    p.components = sets[s.candidate].components;
    p.submodel_nodes = s.submodel_nodes;
    p.partial.resize(s.partial.size());
    for (std::size_t u = 0; u < s.partial.size(); ++u)
      p.partial[u] = s.partial[u] == PartialLabel::unlabeled ? -1 : static_cast<std::int8_t>(s.partial[u]);
    p.labeling = s.labeling;
    p.labeled = s.labeled;
    p.labeled_ones = s.labeled_ones;
    p.lower_bound = s.lower_bound;
    p.time_s = s.time_s;
    out.push_back(std::move(p));
  }
  return out;
}

}  // namespace

void bind_subproblem(py::module_& m) {
  py::class_<PySubproblem>(m, "Subproblem", "One candidate submodel solved by QPBO, lifted to the whole model.")
      .def_readonly("candidate", &PySubproblem::candidate, "Index of the candidate set.")
      .def_readonly("nodes", &PySubproblem::nodes, "The candidate set: its component's nodes, then the added ones.")
      .def_readonly("components", &PySubproblem::components, "Kept components that contributed nodes, its own first.")
      .def_readonly("submodel_nodes", &PySubproblem::submodel_nodes, "Nodes of the induced submodel.")
      .def_property_readonly(
          "partial",
          [](const PySubproblem& s) {
            return py::array_t<std::int8_t>(static_cast<py::ssize_t>(s.partial.size()), s.partial.data());
          },
          "QPBO's persistent labels lifted to the whole model (0 outside the set), -1 for unlabelled, (N,) int8.")
      .def_property_readonly(
          "labeling", [](const PySubproblem& s) { return labeling_to_numpy(s.labeling); },
          "QPBO's (or QPBO-I's) full labelling of the submodel, lifted with 0 outside it.")
      .def_readonly("labeled", &PySubproblem::labeled, "Nodes of the submodel QPBO labelled.")
      .def_readonly("labeled_ones", &PySubproblem::labeled_ones, "Nodes labelled 1 (the inliers).")
      .def_readonly("lower_bound", &PySubproblem::lower_bound, "QPBO's roof dual of the submodel.")
      .def_readonly("time_s", &PySubproblem::time_s, "QPBO's time on the submodel.");

  m.def("solve_candidate_submodels", &solve, py::arg("unaries"), py::arg("pairwise"), py::arg("components"),
        py::kw_only(), py::arg("rule") = "guaranteed", py::arg("min_component") = 3, py::arg("improve_rounds") = 0,
        R"doc(The subproblem theorem (Michel et al. 2017, Propositions 1 and 2) on a fully connected binary model.

unaries: (N, 2); pairwise: an (N, N, 2, 2) array (entries [u, v] with u < v are read) or a callable
pairwise(u, v) -> 2 x 2 table, called once per pair u < v. The model is brought into its normal form
(theta_uv(0,0) = theta_uv(0,1) = theta_uv(1,0) = 0); two nodes are compatible where the normal form's theta(1, 1) is
finite. components: lists of node ids (the first stage's connected inlier components); those smaller than
min_component are dropped. rule: 'guaranteed' (some candidate set always contains an optimum's inliers) or 'paper'.
Every candidate submodel is solved by QPBO (QPBO-I with improve_rounds); a candidate containing an optimum's inliers
gives a partially optimal labelling of the whole model.)doc");
}

}  // namespace gmopt::python
