#pragma once
// The dense table model: any number of labels per node, a unary table per node and a general pairwise table per
// edge. Edges are oriented u < v and a table's row is the label of u. Identical pairwise tables are stored once and
// shared between edges (a 16-label Potts grid needs one 16x16 table, not one per edge).
//
// Build it with TableModelBuilder, which accumulates repeated factors (they add up) and deduplicates tables.
// Costs may be +inf; NaN and -inf are rejected with ModelError.

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "gmopt/core/error.hpp"
#include "gmopt/core/types.hpp"
#include "gmopt/graph/graph.hpp"
#include "gmopt/model/pairwise_functions.hpp"
#include "gmopt/model/unary_table.hpp"

namespace gmopt {

namespace detail {

/// A pool of pairwise tables with content deduplication. Table ids are dense and stable.
template <class T>
class TablePool {
 public:
  struct Shape {
    std::size_t offset;
    Label rows;
    Label cols;
  };

  /// Returns the id of a table equal to `values` (rows x cols), adding it if it is new.
  std::uint32_t intern(const T* values, Label rows, Label cols) {
    const std::size_t size = static_cast<std::size_t>(rows) * cols;
    const std::uint64_t h = hash(values, size, rows, cols);
    auto [first, last] = index_.equal_range(h);
    for (auto it = first; it != last; ++it) {
      const Shape& s = shapes_[it->second];
      if (s.rows == rows && s.cols == cols && equal(values_.data() + s.offset, values, size)) return it->second;
    }
    const auto id = static_cast<std::uint32_t>(shapes_.size());
    shapes_.push_back(Shape{values_.size(), rows, cols});
    values_.insert(values_.end(), values, values + size);
    index_.emplace(h, id);
    return id;
  }

  TableView<T> view(std::uint32_t id) const {
    const Shape& s = shapes_[id];
    return TableView<T>{values_.data() + s.offset, s.rows, s.cols};
  }
  std::size_t size() const noexcept { return shapes_.size(); }
  std::size_t memory_bytes() const noexcept {
    return values_.capacity() * sizeof(T) + shapes_.capacity() * sizeof(Shape) + index_.size() * 32;
  }

 private:
  static bool equal(const T* a, const T* b, std::size_t n) {
    for (std::size_t i = 0; i < n; ++i)
      if (!(a[i] == b[i])) return false;
    return true;
  }
  static std::uint64_t hash(const T* v, std::size_t n, Label rows, Label cols) {
    std::uint64_t h = 0x9e3779b97f4a7c15ull ^ (static_cast<std::uint64_t>(rows) << 32 | cols);
    for (std::size_t i = 0; i < n; ++i) {
      const T x = v[i] == T(0) ? T(0) : v[i];  // +0 and -0 compare equal, so they must hash equal
      std::uint64_t word = 0;
      std::memcpy(&word, &x, sizeof(T));
      h = (h ^ word) * 0xff51afd7ed558ccdull;  // one multiply per entry; mixed below
      h ^= h >> 29;
    }
    return h;
  }

  std::vector<T> values_;
  std::vector<Shape> shapes_;
  std::unordered_multimap<std::uint64_t, std::uint32_t> index_;
};

}  // namespace detail

template <class T = Energy>
class TableModel {
 public:
  using value_type = T;
  using graph_type = Graph;
  using function_type = TableView<T>;
  static constexpr PairwiseKind pairwise_kind = PairwiseKind::table;

  TableModel() = default;

  std::size_t num_nodes() const noexcept { return unary_.num_nodes(); }
  std::size_t num_edges() const noexcept { return graph_.num_edges(); }
  Label num_labels(NodeId u) const { return unary_.num_labels(u); }
  Label max_labels() const noexcept { return unary_.max_labels(); }
  const Graph& graph() const noexcept { return graph_; }
  T constant() const noexcept { return constant_; }

  T unary(NodeId u, Label l) const { return unary_(u, l); }
  const UnaryTable<T>& unaries() const noexcept { return unary_; }
  T pairwise(EdgeId e, Label lu, Label lv) const { return pool_.view(edge_table_[e])(lu, lv); }
  /// The table of edge e (rows = labels of edge(e).u).
  TableView<T> pairwise_function(EdgeId e) const { return pool_.view(edge_table_[e]); }
  /// Id of the shared table edge e uses; edges with equal ids share storage.
  std::uint32_t table_id(EdgeId e) const { return edge_table_[e]; }
  std::size_t num_tables() const noexcept { return pool_.size(); }
  std::size_t memory_bytes() const noexcept {
    return unary_.memory_bytes() + pool_.memory_bytes() + edge_table_.capacity() * sizeof(std::uint32_t);
  }

  /// Mutable access for callers that adjust unaries after building (e.g. clamping evidence).
  UnaryTable<T>& mutable_unaries() noexcept { return unary_; }

 private:
  template <class>
  friend class TableModelBuilder;

  UnaryTable<T> unary_;
  Graph graph_;
  detail::TablePool<T> pool_;
  std::vector<std::uint32_t> edge_table_;
  T constant_ = T(0);
};

/// Accumulates unary, pairwise and constant terms, then builds a TableModel. Repeated terms on the same node or edge
/// add up. Edge ids of the built model follow the order in which each node pair was first given.
template <class T = Energy>
class TableModelBuilder {
 public:
  explicit TableModelBuilder(std::vector<Label> num_labels) : num_labels_(std::move(num_labels)), unary_(num_labels_) {}

  std::size_t num_nodes() const noexcept { return num_labels_.size(); }

  void add_constant(T c) {
    if (!is_valid_cost(c)) throw ModelError("constant term is " + std::to_string(c) + " (NaN and -inf are not costs)");
    constant_ += c;
  }

  /// Adds `values` (one per label of u) to theta_u.
  void add_unary(NodeId u, const std::vector<T>& values) { add_unary(u, values.data(), values.size()); }
  void add_unary(NodeId u, const T* values, std::size_t count) {
    check_node(u, "add_unary");
    if (count != num_labels_[u])
      throw ModelError("add_unary: node " + std::to_string(u) + " has " + std::to_string(num_labels_[u]) +
                       " labels, got " + std::to_string(count) + " costs");
    for (Label l = 0; l < num_labels_[u]; ++l) unary_.add(u, l, values[l]);
  }

  /// Adds a table to theta_uv. `values` is row-major with rows = labels of the *first argument* a and columns =
  /// labels of b; it is transposed if a > b. The pair may be given in either order and more than once.
  void add_pairwise(NodeId a, NodeId b, const std::vector<T>& values) {
    add_pairwise(a, b, values.data(), values.size());
  }
  void add_pairwise(NodeId a, NodeId b, const T* values, std::size_t count) {
    check_node(a, "add_pairwise");
    check_node(b, "add_pairwise");
    if (a == b) throw ModelError("add_pairwise: self-loop on node " + std::to_string(a));
    const Label la = num_labels_[a], lb = num_labels_[b];
    if (count != static_cast<std::size_t>(la) * lb)
      throw ModelError("add_pairwise: edge (" + std::to_string(a) + ", " + std::to_string(b) + ") needs " +
                       std::to_string(static_cast<std::size_t>(la) * lb) + " costs, got " + std::to_string(count));
    for (std::size_t i = 0; i < count; ++i)
      if (!is_valid_cost(values[i]))
        throw ModelError("add_pairwise: entry " + std::to_string(i) + " of edge (" + std::to_string(a) + ", " +
                         std::to_string(b) + ") is " + std::to_string(values[i]) + " (NaN and -inf are not costs)");
    const NodeId u = std::min(a, b), v = std::max(a, b);
    const Label lu = num_labels_[u], lv = num_labels_[v];
    scratch_.resize(count);
    if (a < b) {
      std::copy(values, values + count, scratch_.begin());
    } else {
      for (Label i = 0; i < lu; ++i)
        for (Label j = 0; j < lv; ++j) scratch_[static_cast<std::size_t>(i) * lv + j] = values[static_cast<std::size_t>(j) * lu + i];
    }
    const std::uint64_t key = static_cast<std::uint64_t>(u) << 32 | v;
    auto it = edge_index_.find(key);
    if (it == edge_index_.end()) {
      edge_index_.emplace(key, static_cast<EdgeId>(edges_.size()));
      edges_.push_back(Edge{u, v});
      edge_table_.push_back(pool_.intern(scratch_.data(), lu, lv));
    } else {
      const TableView<T> old = pool_.view(edge_table_[it->second]);
      for (std::size_t i = 0; i < scratch_.size(); ++i) scratch_[i] += old.data[i];
      edge_table_[it->second] = pool_.intern(scratch_.data(), lu, lv);
    }
  }

  /// Builds the model. Tables no longer used after accumulation are dropped.
  TableModel<T> build() && {
    TableModel<T> m;
    m.unary_ = std::move(unary_);
    m.graph_ = Graph(num_labels_.size(), std::move(edges_));
    m.constant_ = constant_;
    std::vector<std::uint32_t> remap(pool_.size(), kUnused);
    m.edge_table_.resize(edge_table_.size());
    for (std::size_t e = 0; e < edge_table_.size(); ++e) {
      std::uint32_t& r = remap[edge_table_[e]];
      if (r == kUnused) {
        const TableView<T> t = pool_.view(edge_table_[e]);
        r = m.pool_.intern(t.data, t.rows, t.cols);
      }
      m.edge_table_[e] = r;
    }
    return m;
  }

 private:
  static constexpr std::uint32_t kUnused = 0xffffffffu;
  void check_node(NodeId u, const char* who) const {
    if (u >= num_labels_.size())
      throw ModelError(std::string(who) + ": node " + std::to_string(u) + " out of range [0, " +
                       std::to_string(num_labels_.size()) + ")");
  }

  std::vector<Label> num_labels_;
  UnaryTable<T> unary_;
  T constant_ = T(0);
  std::vector<Edge> edges_;
  std::vector<std::uint32_t> edge_table_;
  std::unordered_map<std::uint64_t, EdgeId> edge_index_;
  detail::TablePool<T> pool_;
  std::vector<T> scratch_;
};

}  // namespace gmopt
