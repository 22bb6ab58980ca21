#pragma once
// Pairwise cost kinds that solvers can exploit, each recognisable at compile time through its `kind` member:
//
//   Potts<T>               theta(a, b) = 0 if a == b, else weight            (any finite weight)
//   TruncatedLinear<T>     theta(a, b) = weight * min(|a - b|, truncation)    (weight >= 0, truncation >= 0 or +inf)
//   TruncatedQuadratic<T>  theta(a, b) = weight * min((a - b)^2, truncation)  (weight >= 0, truncation >= 0 or +inf)
//   TableView<T>           a general table, row-major, row = label of the edge's first node u (u < v)
//   (functor)              a user callable, see model/functor_model.hpp
//
// Labels are compared as integers, so the truncated kinds suit ordered label sets (disparities, intensities).
// Distance-transform message passing is O(L) for the first three kinds, O(L^2) for tables and functors.

#include <algorithm>
#include <cmath>
#include <string>

#include "gmopt/core/error.hpp"
#include "gmopt/core/types.hpp"

namespace gmopt {

enum class PairwiseKind { potts, truncated_linear, truncated_quadratic, table, functor };

template <class T = Energy>
struct Potts {
  static constexpr PairwiseKind kind = PairwiseKind::potts;
  T weight = T(0);

  // Without a branch: solvers that walk a grid's edges (the move-making ones) meet equal and differing labels in
  // no pattern a predictor learns. weight is finite, so 0 * weight is 0.
  T operator()(Label a, Label b) const noexcept { return static_cast<T>(a != b) * weight; }
  void validate() const {
    if (!std::isfinite(weight)) throw ModelError("Potts: weight must be finite, got " + std::to_string(weight));
  }
};

template <class T = Energy>
struct TruncatedLinear {
  static constexpr PairwiseKind kind = PairwiseKind::truncated_linear;
  T weight = T(0);
  T truncation = infinity<T>();

  T operator()(Label a, Label b) const noexcept {
    const T d = static_cast<T>(a > b ? a - b : b - a);
    return weight * std::min(d, truncation);
  }
  void validate() const {
    if (!(weight >= 0) || !std::isfinite(weight))
      throw ModelError("TruncatedLinear: weight must be finite and >= 0, got " + std::to_string(weight));
    if (!(truncation >= 0)) throw ModelError("TruncatedLinear: truncation must be >= 0, got " + std::to_string(truncation));
  }
};

template <class T = Energy>
struct TruncatedQuadratic {
  static constexpr PairwiseKind kind = PairwiseKind::truncated_quadratic;
  T weight = T(0);
  T truncation = infinity<T>();

  T operator()(Label a, Label b) const noexcept {
    const T d = static_cast<T>(a > b ? a - b : b - a);
    return weight * std::min(d * d, truncation);
  }
  void validate() const {
    if (!(weight >= 0) || !std::isfinite(weight))
      throw ModelError("TruncatedQuadratic: weight must be finite and >= 0, got " + std::to_string(weight));
    if (!(truncation >= 0)) throw ModelError("TruncatedQuadratic: truncation must be >= 0, got " + std::to_string(truncation));
  }
};

/// A non-owning view of a general pairwise table with `rows` x `cols` entries, row-major.
template <class T = Energy>
struct TableView {
  static constexpr PairwiseKind kind = PairwiseKind::table;
  const T* data = nullptr;
  Label rows = 0;
  Label cols = 0;

  T operator()(Label a, Label b) const noexcept { return data[static_cast<std::size_t>(a) * cols + b]; }
  const T* row(Label a) const noexcept { return data + static_cast<std::size_t>(a) * cols; }
  /// Rejects NaN and -inf entries (a view into a caller's memory is checked once, when a model takes it).
  void validate() const {
    for (std::size_t i = 0; i < static_cast<std::size_t>(rows) * cols; ++i)
      if (!is_valid_cost(data[i]))
        throw ModelError("table entry (" + std::to_string(i / cols) + ", " + std::to_string(i % cols) + ") is " +
                         std::to_string(data[i]) + " (NaN and -inf are not costs)");
  }
};

}  // namespace gmopt
