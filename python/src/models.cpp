// gmopt.Model: models from numpy arrays (the unaries and (E, L, L) tables viewed, not copied, when they are
// C-contiguous float64), from per-node lists, from grids and from UAI files.

#include <pybind11/stl.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "py_model.hpp"

namespace gmopt::python {

namespace {

using Doubles = py::array_t<double, py::array::c_style | py::array::forcecast>;

/// The array itself when it is C-contiguous float64 (no copy), else a converted copy.
Doubles doubles(const py::handle& obj, const std::string& what) {
  if (py::isinstance<py::str>(obj) || py::isinstance<py::bytes>(obj))
    throw py::type_error(what + ": expected numbers, got a string");
  const py::array any = py::array::ensure(obj);
  if (!any) throw py::type_error(what + ": expected an array of numbers");
  const char kind = any.dtype().kind();
  if (kind != 'f' && kind != 'i' && kind != 'u' && kind != 'b')
    throw py::type_error(what + ": expected real numbers, got dtype " + std::string(py::str(any.dtype())));
  return Doubles::ensure(any);
}

std::vector<Edge> edges_from(const py::handle& obj, std::size_t nodes) {
  const auto a = integers(obj, "edges");
  if (a.size() == 0) return {};
  if (a.ndim() != 2 || a.shape(1) != 2)
    throw py::value_error("edges: expected shape (E, 2), got " + std::string(py::str(a.attr("shape"))));
  std::vector<Edge> out(static_cast<std::size_t>(a.shape(0)));
  const std::int64_t* p = a.data();
  for (std::size_t e = 0; e < out.size(); ++e) {
    const std::int64_t u = p[2 * e], v = p[2 * e + 1];
    if (u < 0 || v < 0 || static_cast<std::uint64_t>(u) >= nodes || static_cast<std::uint64_t>(v) >= nodes)
      throw py::value_error("edges: edge " + std::to_string(e) + " (" + std::to_string(u) + ", " + std::to_string(v) +
                            ") refers to a node outside [0, " + std::to_string(nodes) + ")");
    out[e] = Edge{static_cast<NodeId>(u), static_cast<NodeId>(v)};
  }
  return out;
}

/// A scalar for every edge, or one value per edge.
std::vector<double> per_edge(const py::handle& obj, std::size_t edges, const std::string& what) {
  const Doubles a = doubles(obj, what);
  if (a.ndim() == 0) return std::vector<double>(edges, *a.data());
  if (a.ndim() != 1 || static_cast<std::size_t>(a.shape(0)) != edges)
    throw py::value_error(what + ": expected a number or shape (" + std::to_string(edges) + ",), got shape " +
                          std::string(py::str(a.attr("shape"))));
  return std::vector<double>(a.data(), a.data() + edges);
}

struct Terms {
  py::object pairwise, potts, truncated_linear, truncated_quadratic, truncation;
  const char* chosen() const {
    int n = 0;
    const char* name = nullptr;
    const std::pair<const char*, const py::object*> all[] = {
        {"pairwise", &pairwise}, {"potts", &potts}, {"truncated_linear", &truncated_linear},
        {"truncated_quadratic", &truncated_quadratic}};
    for (const auto& [k, v] : all)
      if (!v->is_none()) {
        ++n;
        name = k;
      }
    if (n > 1) throw py::value_error("give one of pairwise, potts, truncated_linear, truncated_quadratic");
    if (!truncation.is_none() && (n == 0 || (std::string(name) != "truncated_linear" && std::string(name) != "truncated_quadratic")))
      throw py::value_error("truncation goes with truncated_linear or truncated_quadratic");
    return name;
  }
};

template <class F>
std::vector<F> parametric(const py::object& weights, const py::object& truncation, std::size_t edges, const char* what) {
  const std::vector<double> w = per_edge(weights, edges, what);
  const std::vector<double> t = truncation.is_none() ? std::vector<double>(edges, infinity<double>())
                                                     : per_edge(truncation, edges, "truncation");
  std::vector<F> out(edges);
  for (std::size_t e = 0; e < edges; ++e) {
    if constexpr (F::kind == PairwiseKind::potts) out[e] = F{w[e]};
    else out[e] = F{w[e], t[e]};
    try {
      out[e].validate();
    } catch (const ModelError& err) {
      throw ModelError("edge " + std::to_string(e) + ": " + err.what());
    }
  }
  return out;
}

/// (E, L, L) tables, rows the labels of the edge's first node as given. Edges given as (v, u) with v > u get a
/// transposed copy (the library stores every edge as u < v); the others are views into the array.
void table_arrays(PyModel& out, UnaryArray<double> un, Graph graph, const std::vector<Edge>& given,
                  const py::handle& pairwise, double constant) {
  const std::size_t E = given.size();
  const Label L = un.max_labels();
  const Doubles t = doubles(pairwise, "pairwise");
  if (t.ndim() != 3 || static_cast<std::size_t>(t.shape(0)) != E || static_cast<Label>(t.shape(1)) != L ||
      static_cast<Label>(t.shape(2)) != L)
    throw py::value_error("pairwise: expected shape (" + std::to_string(E) + ", " + std::to_string(L) + ", " +
                          std::to_string(L) + "), got " + std::string(py::str(t.attr("shape"))));
  const std::size_t LL = static_cast<std::size_t>(L) * L;
  std::size_t flipped = 0;
  for (const Edge& e : given) flipped += e.u > e.v;
  out.owned_entries.resize(flipped * LL);
  std::vector<TableView<double>> views(E);
  std::size_t next = 0;
  for (std::size_t e = 0; e < E; ++e) {
    const double* src = t.data() + e * LL;
    if (given[e].u < given[e].v) {
      views[e] = TableView<double>{src, L, L};
      continue;
    }
    double* dst = out.owned_entries.data() + next * LL;
    ++next;
    for (Label a = 0; a < L; ++a)
      for (Label b = 0; b < L; ++b) dst[static_cast<std::size_t>(b) * L + a] = src[static_cast<std::size_t>(a) * L + b];
    views[e] = TableView<double>{dst, L, L};
  }
  out.model.emplace<TableArrays>(un, std::move(graph), std::move(views), constant);
  out.keep.push_back(py::reinterpret_borrow<py::object>(t));
}

/// Label counts that differ per node: a TableModel (copied), pairwise as a list of (L_u, L_v) arrays or a kind.
void per_node_lists(PyModel& out, const py::list& unaries, const py::handle& edges_obj, const Terms& terms,
                    double constant) {
  std::vector<std::vector<double>> rows;
  std::vector<Label> labels;
  for (std::size_t u = 0; u < unaries.size(); ++u) {
    const Doubles r = doubles(unaries[u], "unaries[" + std::to_string(u) + "]");
    if (r.ndim() != 1 || r.size() == 0)
      throw py::value_error("unaries[" + std::to_string(u) + "]: expected a non-empty 1-D array");
    rows.emplace_back(r.data(), r.data() + r.size());
    labels.push_back(static_cast<Label>(r.size()));
  }
  const std::vector<Edge> given = edges_from(edges_obj, labels.size());
  const char* kind = terms.chosen();
  TableModelBuilder<double> b(labels);
  b.add_constant(constant);
  for (std::size_t u = 0; u < rows.size(); ++u) b.add_unary(static_cast<NodeId>(u), rows[u]);
  if (!given.empty() && kind == nullptr)
    throw py::value_error("edges need pairwise terms: give pairwise, potts, truncated_linear or truncated_quadratic");
  const std::string k = kind ? kind : "";
  const bool lists = k == "pairwise";
  const py::list tables = lists ? py::list(terms.pairwise) : py::list();
  if (lists && tables.size() != given.size())
    throw py::value_error("pairwise: expected one table per edge (" + std::to_string(given.size()) + "), got " +
                          std::to_string(tables.size()));
  // A kind's terms through the library's own functions (and their validate()), written out as tables.
  std::vector<Potts<double>> potts;
  std::vector<TruncatedLinear<double>> linear;
  std::vector<TruncatedQuadratic<double>> quadratic;
  if (k == "potts") potts = parametric<Potts<double>>(terms.potts, terms.truncation, given.size(), "potts");
  if (k == "truncated_linear")
    linear = parametric<TruncatedLinear<double>>(terms.truncated_linear, terms.truncation, given.size(), kind);
  if (k == "truncated_quadratic")
    quadratic = parametric<TruncatedQuadratic<double>>(terms.truncated_quadratic, terms.truncation, given.size(), kind);
  for (std::size_t e = 0; e < given.size(); ++e) {
    const Label la = labels[given[e].u], lb = labels[given[e].v];
    std::vector<double> t(static_cast<std::size_t>(la) * lb);
    if (lists) {
      const Doubles a = doubles(tables[e], "pairwise[" + std::to_string(e) + "]");
      if (a.ndim() != 2 || static_cast<Label>(a.shape(0)) != la || static_cast<Label>(a.shape(1)) != lb)
        throw py::value_error("pairwise[" + std::to_string(e) + "]: expected shape (" + std::to_string(la) + ", " +
                              std::to_string(lb) + ")");
      std::copy(a.data(), a.data() + a.size(), t.begin());
    } else {
      for (Label i = 0; i < la; ++i)
        for (Label j = 0; j < lb; ++j)
          t[static_cast<std::size_t>(i) * lb + j] = !potts.empty() ? potts[e](i, j)
                                                    : !linear.empty() ? linear[e](i, j)
                                                                      : quadratic[e](i, j);
    }
    b.add_pairwise(given[e].u, given[e].v, t);
  }
  out.model.emplace<Table>(std::move(b).build());
}

std::unique_ptr<PyModel> make_model(const py::object& unaries, const py::object& edges_obj, const Terms& terms,
                                    double constant) {
  auto out = std::make_unique<PyModel>();
  if (py::isinstance<py::list>(unaries) || py::isinstance<py::tuple>(unaries)) {
    per_node_lists(*out, py::list(unaries), edges_obj, terms, constant);
    return out;
  }
  const Doubles u = doubles(unaries, "unaries");
  if (u.ndim() != 2 || u.shape(0) == 0 || u.shape(1) == 0)
    throw py::value_error("unaries: expected shape (N, L) with N, L >= 1, got " + std::string(py::str(u.attr("shape"))) +
                          " (a list of 1-D arrays for label counts that differ)");
  const auto N = static_cast<std::size_t>(u.shape(0));
  const auto L = static_cast<Label>(u.shape(1));
  const UnaryArray<double> un(u.data(), N, L);
  const std::vector<Edge> given = edges_from(edges_obj, N);
  Graph graph(N, given);
  const std::size_t E = given.size();
  const char* kind = terms.chosen();
  if (kind == nullptr && E > 0)
    throw py::value_error("edges need pairwise terms: give pairwise, potts, truncated_linear or truncated_quadratic");
  const std::string k = kind ? kind : "potts";
  if (k == "pairwise") {
    table_arrays(*out, un, std::move(graph), given, terms.pairwise, constant);
  } else if (k == "potts") {
    const py::object w = terms.potts.is_none() ? py::object(py::float_(0.0)) : terms.potts;
    out->model.emplace<PottsArrays>(un, std::move(graph), parametric<Potts<double>>(w, terms.truncation, E, "potts"),
                                    constant);
  } else if (k == "truncated_linear") {
    out->model.emplace<LinearArrays>(
        un, std::move(graph), parametric<TruncatedLinear<double>>(terms.truncated_linear, terms.truncation, E, k.c_str()),
        constant);
  } else {
    out->model.emplace<QuadraticArrays>(
        un, std::move(graph),
        parametric<TruncatedQuadratic<double>>(terms.truncated_quadratic, terms.truncation, E, k.c_str()), constant);
  }
  out->keep.push_back(py::reinterpret_borrow<py::object>(u));
  return out;
}

UaiDomain domain_from(const std::string& d) {
  if (d == "automatic" || d == "auto") return UaiDomain::automatic;
  if (d == "probability") return UaiDomain::probability;
  if (d == "log") return UaiDomain::log;
  throw py::value_error("domain: expected 'automatic', 'probability' or 'log', got '" + d + "'");
}

/// A file's model; a Potts model with one label count becomes a Potts ArrayModel over the file model's unaries,
/// so that the solvers take their O(L) paths, as gmopt-solve does.
std::unique_ptr<PyModel> read_model(const std::string& path, const std::string& domain, bool detect_potts) {
  auto out = std::make_unique<PyModel>();
  std::shared_ptr<Table> table;
  {
    py::gil_scoped_release release;
    table = std::make_shared<Table>(read_uai(path, domain_from(domain)));
  }
  const std::size_t N = table->num_nodes();
  const Label L = table->max_labels();
  bool uniform = N > 0;
  for (std::size_t u = 0; u < N && uniform; ++u) uniform = table->num_labels(static_cast<NodeId>(u)) == L;
  std::optional<PottsModel<double>> potts;
  if (detect_potts && uniform) potts = as_potts(*table);
  if (potts) {
    std::vector<Potts<double>> fns(table->num_edges());
    for (std::size_t e = 0; e < fns.size(); ++e) fns[e] = potts->pairwise_function(static_cast<EdgeId>(e));
    out->model.emplace<PottsArrays>(UnaryArray<double>(table->unaries().row(0), N, L), table->graph(), std::move(fns),
                                    potts->constant());
    out->owned_table = table;
  } else {
    out->model.emplace<Table>(std::move(*table));
  }
  return out;
}

py::object unaries_of(const py::object& self) {
  const PyModel& pm = self.cast<const PyModel&>();
  const std::size_t N = pm.num_nodes();
  return pm.visit([&](const auto& m) -> py::object {
    const Label L = m.max_labels();
    bool uniform = true;
    for (std::size_t u = 0; u < N && uniform; ++u) uniform = m.num_labels(static_cast<NodeId>(u)) == L;
    if (uniform && N > 0) {
      const double* p = m.unaries().row(0);
      py::array_t<double> a({static_cast<py::ssize_t>(N), static_cast<py::ssize_t>(L)},
                            {static_cast<py::ssize_t>(L * sizeof(double)), static_cast<py::ssize_t>(sizeof(double))}, p,
                            self);
      a.attr("setflags")(py::arg("write") = false);
      return std::move(a);
    }
    py::list rows;
    for (std::size_t u = 0; u < N; ++u) {
      const auto n = m.num_labels(static_cast<NodeId>(u));
      rows.append(py::array_t<double>(static_cast<py::ssize_t>(n), m.unaries().row(static_cast<NodeId>(u))));
    }
    return std::move(rows);
  });
}

py::array_t<std::int64_t> edges_of(const PyModel& pm) {
  return pm.visit([](const auto& m) {
    py::array_t<std::int64_t> a({static_cast<py::ssize_t>(m.num_edges()), py::ssize_t{2}});
    auto w = a.template mutable_unchecked<2>();
    for (std::size_t e = 0; e < m.num_edges(); ++e) {
      const Edge& ed = m.graph().edge(static_cast<EdgeId>(e));
      w(static_cast<py::ssize_t>(e), 0) = ed.u;
      w(static_cast<py::ssize_t>(e), 1) = ed.v;
    }
    return a;
  });
}

py::array_t<std::int64_t> grid_edges(std::size_t height, std::size_t width, int connectivity) {
  if (connectivity != 4 && connectivity != 8) throw py::value_error("connectivity: expected 4 or 8");
  if (height == 0 || width == 0) throw py::value_error("grid: height and width must be >= 1");
  const Graph g = grid_graph(width, height, connectivity == 4 ? Stencil::four_connected() : Stencil::eight_connected());
  py::array_t<std::int64_t> a({static_cast<py::ssize_t>(g.num_edges()), py::ssize_t{2}});
  auto w = a.mutable_unchecked<2>();
  for (std::size_t e = 0; e < g.num_edges(); ++e) {
    w(static_cast<py::ssize_t>(e), 0) = g.edge(static_cast<EdgeId>(e)).u;
    w(static_cast<py::ssize_t>(e), 1) = g.edge(static_cast<EdgeId>(e)).v;
  }
  return a;
}

}  // namespace

std::string PyModel::kind() const {
  return visit([](const auto& m) -> std::string {
    using M = std::decay_t<decltype(m)>;
    switch (M::pairwise_kind) {
      case PairwiseKind::potts: return "potts";
      case PairwiseKind::truncated_linear: return "truncated_linear";
      case PairwiseKind::truncated_quadratic: return "truncated_quadratic";
      default: return "table";
    }
  });
}

py::array_t<std::int64_t> integers(const py::handle& x, const std::string& what) {
  const py::array any = py::array::ensure(x);
  if (!any) throw py::type_error(what + ": expected integers");
  const char kind = any.dtype().kind();
  if (kind != 'i' && kind != 'u' && any.size() > 0)
    throw py::type_error(what + ": expected integers, got dtype " + std::string(py::str(any.dtype())));
  return py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>::ensure(any);
}

std::vector<Label> indices_below(const py::handle& x, const std::string& what, std::size_t bound) {
  const auto a = integers(x, what);
  if (a.ndim() > 1) throw py::value_error(what + ": expected a 1-D sequence");
  std::vector<Label> out(static_cast<std::size_t>(a.size()));
  for (std::size_t i = 0; i < out.size(); ++i) {
    const std::int64_t l = a.data()[i];
    if (l < 0 || static_cast<std::uint64_t>(l) >= bound)
      throw py::value_error(what + ": " + std::to_string(l) + " is outside [0, " + std::to_string(bound) + ")");
    out[i] = static_cast<Label>(l);
  }
  return out;
}

Labeling labeling_from(const PyModel& model, const py::handle& x, const char* what) {
  const auto a = integers(x, what);
  const std::size_t N = model.num_nodes();
  if (a.ndim() != 1 || static_cast<std::size_t>(a.size()) != N)
    throw py::value_error(std::string(what) + ": expected " + std::to_string(N) + " labels, got shape " +
                          std::string(py::str(a.attr("shape"))));
  Labeling out(N);
  for (std::size_t u = 0; u < N; ++u) {
    const std::int64_t l = a.data()[u];
    const Label n = model.num_labels(static_cast<NodeId>(u));
    if (l < 0 || l >= static_cast<std::int64_t>(n))
      throw py::value_error(std::string(what) + ": label " + std::to_string(l) + " of node " + std::to_string(u) +
                            " is outside [0, " + std::to_string(n) + ")");
    out[u] = static_cast<Label>(l);
  }
  return out;
}

py::array_t<std::int32_t> labeling_to_numpy(const Labeling& x) {
  py::array_t<std::int32_t> a(static_cast<py::ssize_t>(x.size()));
  std::int32_t* p = a.mutable_data();
  for (std::size_t i = 0; i < x.size(); ++i) p[i] = static_cast<std::int32_t>(x[i]);
  return a;
}

void register_exceptions(py::module_& m) {
  (void)m;
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const ModelError& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    } catch (const ParseError& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    }
  });
}

void bind_models(py::module_& m) {
  py::class_<PyModel>(m, "Model", R"doc(
A pairwise model E(x) = constant + sum_u unary[u, x_u] + sum_(u,v) pairwise_uv(x_u, x_v).

Model(unaries, edges, *, pairwise=None, potts=None, truncated_linear=None, truncated_quadratic=None,
      truncation=None, constant=0.0)

unaries: (N, L) array, every node with L labels; a C-contiguous float64 array is used in place, not copied (keep
  it unchanged while the model lives). A list of N 1-D arrays gives label counts that differ per node (copied).
edges: (E, 2) integer array of node pairs; an edge (u, v) with u > v is stored as (v, u), its table transposed.
Pairwise terms, one of:
  pairwise: (E, L, L) array, pairwise[e, a, b] the cost of x_u = a, x_v = b for edges[e] = (u, v) (viewed in place
    when C-contiguous float64; a list of (L_u, L_v) arrays with per-node lists of unaries);
  potts: a weight for every edge, or an (E,) array: cost w when the labels differ;
  truncated_linear / truncated_quadratic: weights w (scalar or (E,)) with `truncation` t (scalar or (E,), default
    infinity): w min(|a - b|, t), w min((a - b)^2, t).
Costs may be +inf (hard constraints); NaN and -inf raise ValueError.)doc")
      .def(py::init([](const py::object& unaries, const py::object& edges, const py::object& pairwise,
                       const py::object& potts, const py::object& truncated_linear,
                       const py::object& truncated_quadratic, const py::object& truncation, double constant) {
             return make_model(unaries, edges, Terms{pairwise, potts, truncated_linear, truncated_quadratic, truncation},
                               constant);
           }),
           py::arg("unaries"), py::arg("edges"), py::kw_only(), py::arg("pairwise") = py::none(),
           py::arg("potts") = py::none(), py::arg("truncated_linear") = py::none(),
           py::arg("truncated_quadratic") = py::none(), py::arg("truncation") = py::none(), py::arg("constant") = 0.0)
      .def_property_readonly("num_nodes", &PyModel::num_nodes, "Number of nodes N.")
      .def_property_readonly(
          "num_edges", &PyModel::num_edges, "Number of edges E.")
      .def_property_readonly(
          "max_labels", &PyModel::max_labels, "The largest label count of a node.")
      .def_property_readonly(
          "num_labels",
          [](const PyModel& pm) {
            py::array_t<std::int32_t> a(static_cast<py::ssize_t>(pm.num_nodes()));
            for (std::size_t u = 0; u < pm.num_nodes(); ++u)
              a.mutable_data()[u] = static_cast<std::int32_t>(pm.num_labels(static_cast<NodeId>(u)));
            return a;
          },
          "Label count of every node, (N,) int32.")
      .def_property_readonly(
          "constant", [](const PyModel& pm) { return pm.visit([](const auto& x) { return x.constant(); }); },
          "The energy's constant term.")
      .def_property_readonly("kind", &PyModel::kind,
                             "The pairwise kind the solvers see: 'potts', 'truncated_linear', 'truncated_quadratic' "
                             "or 'table'.")
      .def_property_readonly("edges", &edges_of, "The edges as stored, (E, 2) int64, u < v in every row.")
      .def_property_readonly("unaries", &unaries_of,
                             "The unary costs: a read-only (N, L) view of the model's own array (the caller's "
                             "array when it was used in place), or a list of arrays when label counts differ.")
      .def(
          "energy",
          [](const PyModel& pm, const py::object& x) {
            const Labeling l = labeling_from(pm, x, "labeling");
            return pm.visit([&](const auto& mm) { return static_cast<double>(gmopt::energy(mm, l)); });
          },
          py::arg("labeling"), "The exact energy of a labelling (summed exactly, rounded once).")
      .def("__repr__", [](const PyModel& pm) {
        return "<gmopt.Model: " + std::to_string(pm.num_nodes()) + " nodes, " +
               std::to_string(pm.num_edges()) + " edges, " + std::to_string(pm.max_labels()) + " labels, " + pm.kind() +
               ">";
      });

  m.def("grid_edges", &grid_edges, py::arg("height"), py::arg("width"), py::arg("connectivity") = 4,
        R"doc(The edges of a height x width pixel grid, (E, 2) int64: node y * width + x; 4-connected (right, down)
or 8-connected (and both diagonals), in raster order of their first node (the order per-edge weights follow).)doc");
  m.def("read_uai", &read_model, py::arg("path"), py::arg("domain") = "automatic", py::arg("detect_potts") = true,
        R"doc(Reads a UAI (or toulbar2 .LG, gzip allowed) pairwise model. domain: 'automatic' (log for .LG names),
'probability' or 'log'. With detect_potts, a model whose every table is Potts (and every node has the same label
count) becomes a Potts model, so that the solvers take their O(L) paths. A malformed file raises ValueError naming
the file and line.)doc");
  m.def(
      "write_uai",
      [](const PyModel& pm, const std::string& path, const std::string& domain) {
        pm.visit([&](const auto& x) { write_uai(path, x, domain_from(domain)); });
      },
      py::arg("model"), py::arg("path"), py::arg("domain") = "automatic",
      "Writes the model as a UAI file (probability domain, or log for .LG names / domain='log').");
}

}  // namespace gmopt::python
