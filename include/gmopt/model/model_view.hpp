#pragma once
// The common part of views: models that read another model through a pointer and change some of its costs
// (qpbo.hpp's ClampedView, optimality/normal_form.hpp's NormalFormView, solvers/fusion.hpp's FusionView). The view
// keeps the model's graph, nodes and edges; a view class derives from ModelView<M, View> (or BinaryModelView for
// two labels per node) and supplies constant(), unary() and pairwise_at(); pairwise(e, a, b) comes from
// pairwise_at in the edge's own orientation.

#include <cstddef>
#include <type_traits>

#include "gmopt/core/types.hpp"
#include "gmopt/model/concept.hpp"

namespace gmopt::detail {

template <class M, class View>
class ModelView {
 public:
  using value_type = value_type_t<M>;
  using graph_type = typename std::decay_t<M>::graph_type;

  explicit ModelView(const M& m) noexcept : m_(&m) {}
  std::size_t num_nodes() const noexcept { return m_->num_nodes(); }
  std::size_t num_edges() const noexcept { return m_->num_edges(); }
  const graph_type& graph() const noexcept { return m_->graph(); }
  value_type pairwise(EdgeId e, Label a, Label b) const {
    const auto ed = m_->graph().edge(e);
    return static_cast<const View&>(*this).pairwise_at(e, ed.u, ed.v, a, b);
  }

 protected:
  const M* m_;
};

/// A view with two labels at every node.
template <class M, class View>
class BinaryModelView : public ModelView<M, View> {
 public:
  using ModelView<M, View>::ModelView;
  Label num_labels(NodeId) const noexcept { return 2; }
  Label max_labels() const noexcept { return 2; }
};

}  // namespace gmopt::detail
