#pragma once
// Unary cost storage of the dense models: one contiguous array, node u's costs at [offset(u), offset(u + 1)).
//   UnaryTable<T>  owns its costs, any label count per node
//   UnaryArray<T>  a view of the caller's row-major (nodes x labels) array, one label count for every node: nothing
//                  is copied (numpy arrays from the Python module, a cost volume of the caller's); the caller keeps
//                  the array alive and unchanged while a model uses it

#include <algorithm>
#include <cstddef>
#include <string>
#include <vector>

#include "gmopt/core/error.hpp"
#include "gmopt/core/types.hpp"

namespace gmopt {

template <class T = Energy>
class UnaryTable {
 public:
  UnaryTable() = default;

  /// All costs zero. Every node needs at least one label.
  explicit UnaryTable(const std::vector<Label>& num_labels) : offsets_(num_labels.size() + 1, 0) {
    for (std::size_t u = 0; u < num_labels.size(); ++u) {
      if (num_labels[u] == 0) throw ModelError("node " + std::to_string(u) + " has no labels");
      offsets_[u + 1] = offsets_[u] + num_labels[u];
    }
    values_.assign(offsets_.back(), T(0));
  }

  std::size_t num_nodes() const noexcept { return offsets_.size() - 1; }
  Label num_labels(NodeId u) const { return static_cast<Label>(offsets_[u + 1] - offsets_[u]); }
  Label max_labels() const noexcept {
    std::size_t m = 0;
    for (std::size_t u = 0; u + 1 < offsets_.size(); ++u) m = std::max(m, offsets_[u + 1] - offsets_[u]);
    return static_cast<Label>(m);
  }

  T operator()(NodeId u, Label l) const { return values_[offsets_[u] + l]; }
  const T* row(NodeId u) const { return values_.data() + offsets_[u]; }

  /// Sets theta_u(l); rejects NaN and -inf.
  void set(NodeId u, Label l, T value) {
    check(u, l, value);
    values_[offsets_[u] + l] = value;
  }
  /// Adds to theta_u(l); rejects NaN and -inf.
  void add(NodeId u, Label l, T value) {
    check(u, l, value);
    values_[offsets_[u] + l] += value;
  }

  std::size_t memory_bytes() const noexcept { return values_.capacity() * sizeof(T) + offsets_.capacity() * sizeof(std::size_t); }

 private:
  void check(NodeId u, Label l, T value) const {
    if (u >= num_nodes()) throw ModelError("unary: node " + std::to_string(u) + " out of range");
    if (l >= num_labels(u))
      throw ModelError("unary: label " + std::to_string(l) + " of node " + std::to_string(u) + " out of range [0, " +
                       std::to_string(num_labels(u)) + ")");
    if (!is_valid_cost(value))
      throw ModelError("unary: cost of node " + std::to_string(u) + " label " + std::to_string(l) + " is " +
                       std::to_string(value) + " (NaN and -inf are not costs)");
  }

  std::vector<std::size_t> offsets_{0};
  std::vector<T> values_;
};

template <class T = Energy>
class UnaryArray {
 public:
  UnaryArray() = default;

  /// `data` holds nodes x labels costs, node u's at data[u * labels + l]. Checked once: NaN and -inf are rejected.
  UnaryArray(const T* data, std::size_t nodes, Label labels) : data_(data), nodes_(nodes), labels_(labels) {
    if (labels == 0 && nodes > 0) throw ModelError("unary array: nodes need at least one label");
    for (std::size_t i = 0; i < nodes * labels; ++i) {
      if (!is_valid_cost(data[i]))
        throw ModelError("unary: cost of node " + std::to_string(i / labels) + " label " + std::to_string(i % labels) +
                         " is " + std::to_string(data[i]) + " (NaN and -inf are not costs)");
    }
  }

  std::size_t num_nodes() const noexcept { return nodes_; }
  Label num_labels(NodeId) const noexcept { return labels_; }
  Label max_labels() const noexcept { return labels_; }
  T operator()(NodeId u, Label l) const { return data_[static_cast<std::size_t>(u) * labels_ + l]; }
  const T* row(NodeId u) const { return data_ + static_cast<std::size_t>(u) * labels_; }
  const T* data() const noexcept { return data_; }
  std::size_t memory_bytes() const noexcept { return 0; }  ///< the caller's memory

 private:
  const T* data_ = nullptr;
  std::size_t nodes_ = 0;
  Label labels_ = 0;
};

}  // namespace gmopt
