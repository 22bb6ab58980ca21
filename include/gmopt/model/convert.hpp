#pragma once
// Conversions between model kinds: materialise any sparse model as tables, or recognise a table model as Potts.

#include <cmath>
#include <cstddef>
#include <optional>
#include <vector>

#include "gmopt/graph/graph.hpp"
#include "gmopt/model/concept.hpp"
#include "gmopt/model/parametric_model.hpp"
#include "gmopt/model/table_model.hpp"

namespace gmopt {

/// A TableModel with the same energy as m for every labelling, edges in m's edge-id order. Materialises every edge's
/// table, so for a CompleteGraph model it costs O(n^2 L^2) memory: only on request, never behind a solver's back.
template <class M>
TableModel<value_type_t<M>> to_table_model(const M& m) {
  using T = value_type_t<M>;
  std::vector<Label> labels(m.num_nodes());
  for (std::size_t u = 0; u < labels.size(); ++u) labels[u] = m.num_labels(static_cast<NodeId>(u));
  TableModelBuilder<T> b(labels);
  b.add_constant(m.constant());
  std::vector<T> row;
  for (std::size_t u = 0; u < labels.size(); ++u) {
    row.resize(labels[u]);
    for (Label l = 0; l < labels[u]; ++l) row[l] = m.unary(static_cast<NodeId>(u), l);
    b.add_unary(static_cast<NodeId>(u), row);
  }
  const auto& g = m.graph();
  std::vector<T> table;
  for (std::size_t e = 0; e < g.num_edges(); ++e) {
    const Edge ed = g.edge(static_cast<EdgeId>(e));
    table.resize(static_cast<std::size_t>(labels[ed.u]) * labels[ed.v]);
    if constexpr (detail::has_pairwise_table<M>::value) {
      m.pairwise_table(ed.u, ed.v, table.data());  // the model's whole-table fill (vectorised functors)
    } else {
      for (Label a = 0; a < labels[ed.u]; ++a)
        for (Label c = 0; c < labels[ed.v]; ++c)
          table[static_cast<std::size_t>(a) * labels[ed.v] + c] = pairwise_cost(m, static_cast<EdgeId>(e), ed.u, ed.v, a, c);
    }
    b.add_pairwise(ed.u, ed.v, table);
  }
  return std::move(b).build();
}

/// If every table of m has one value d on its diagonal (a == b) and one finite value w off it, returns the Potts model
/// with weight w - d per edge and the d's moved into the constant (same energy for every labelling). Otherwise
/// nullopt. Unaries are copied as they are.
template <class T>
std::optional<PottsModel<T>> as_potts(const TableModel<T>& m) {
  std::vector<Potts<T>> fns(m.num_edges());
  T constant = m.constant();
  for (std::size_t e = 0; e < m.num_edges(); ++e) {
    const TableView<T> t = m.pairwise_function(static_cast<EdgeId>(e));
    bool have_d = false, have_w = false;
    T d = 0, w = 0;
    for (Label a = 0; a < t.rows; ++a) {
      for (Label b = 0; b < t.cols; ++b) {
        const T x = t(a, b);
        if (!std::isfinite(x)) return std::nullopt;
        T& slot = a == b ? d : w;
        bool& have = a == b ? have_d : have_w;
        if (!have) {
          slot = x;
          have = true;
        } else if (!(slot == x)) {
          return std::nullopt;
        }
      }
    }
    if (!have_d) d = w;  // no diagonal entry at all (cannot happen with >= 1 label each): constant table
    if (!have_w) w = d;  // 1x1 table
    constant += d;
    fns[e] = Potts<T>{w - d};
  }
  return PottsModel<T>(m.unaries(), m.graph(), std::move(fns), constant);
}

}  // namespace gmopt
