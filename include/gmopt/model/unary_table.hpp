#pragma once
// Unary cost storage shared by the dense models: one contiguous array, node u's costs at [offset(u), offset(u + 1)).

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

}  // namespace gmopt
