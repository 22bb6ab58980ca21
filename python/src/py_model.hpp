#pragma once
// The model behind gmopt.Model: one of the library's model types over numpy arrays, and the arrays it views.
//
// Kinds: an ArrayModel (every node with the same label count; the unaries, and a (E, L, L) table array, are the
// caller's numpy memory when it is C-contiguous float64, not copied) with Potts, truncated linear, truncated
// quadratic or table terms, or a TableModel (label counts that differ per node, models read from files).

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <memory>
#include <string>
#include <variant>
#include <vector>

#include <gmopt/gmopt.hpp>

namespace gmopt::python {

namespace py = pybind11;

using Table = TableModel<double>;
template <class F>
using Arrays = ArrayModel<F, double>;
using PottsArrays = Arrays<Potts<double>>;
using LinearArrays = Arrays<TruncatedLinear<double>>;
using QuadraticArrays = Arrays<TruncatedQuadratic<double>>;
using TableArrays = Arrays<TableView<double>>;
using AnyModel = std::variant<Table, PottsArrays, LinearArrays, QuadraticArrays, TableArrays>;

/// A model and what keeps its memory alive. Not copyable: the model may point into `owned_*` and `keep`.
struct PyModel {
  AnyModel model;
  std::vector<py::object> keep;            ///< numpy arrays the model views
  std::shared_ptr<const Table> owned_table; ///< a file's model whose unaries an ArrayModel views
  std::vector<double> owned_entries;        ///< table entries that had to be copied (edges given as (v, u), v > u)

  PyModel() = default;
  PyModel(const PyModel&) = delete;
  PyModel& operator=(const PyModel&) = delete;

  template <class Fn>
  decltype(auto) visit(Fn&& fn) const {
    return std::visit(std::forward<Fn>(fn), model);
  }
  std::size_t num_nodes() const {
    return visit([](const auto& m) { return m.num_nodes(); });
  }
  Label num_labels(NodeId u) const {
    return visit([u](const auto& m) { return m.num_labels(u); });
  }
  std::size_t num_edges() const {
    return visit([](const auto& m) { return m.num_edges(); });
  }
  Label max_labels() const {
    return visit([](const auto& m) { return m.max_labels(); });
  }
  /// "potts", "truncated_linear", "truncated_quadratic" or "table".
  std::string kind() const;
};

/// The library's exceptions as Python's: ModelError -> ValueError, ParseError -> ValueError naming the file.
void register_exceptions(py::module_& m);
void bind_models(py::module_& m);
void bind_solvers(py::module_& m);
void bind_subproblem(py::module_& m);

/// Any integer sequence or array as a C-contiguous int64 array (a copy unless it is one); TypeError for anything
/// else (floats, strings, objects). An empty sequence is accepted whatever its dtype.
py::array_t<std::int64_t> integers(const py::handle& x, const std::string& what);
/// Integers in [0, bound), as a 1-D sequence; ValueError naming `what` and the first one outside.
std::vector<Label> indices_below(const py::handle& x, const std::string& what, std::size_t bound);
/// A labelling from Python (any integer sequence), checked against the model: length and label ranges.
Labeling labeling_from(const PyModel& model, const py::handle& x, const char* what);
/// A labelling as a numpy int32 array.
py::array_t<std::int32_t> labeling_to_numpy(const Labeling& x);

}  // namespace gmopt::python
