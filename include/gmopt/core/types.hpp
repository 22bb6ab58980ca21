#pragma once
// Basic vocabulary of gmopt: node, label and edge ids, energy values and infinity.
//
// Every model in gmopt describes an energy to be *minimised*
//
//   E(x) = const + sum_u theta_u(x_u) + sum_{uv in E} theta_uv(x_u, x_v),
//
// where edges are stored with u < v and a pairwise table's row is the label of u.
//
// Infinity: any cost may be +inf (a hard constraint, e.g. a zero entry of a UAI potential). A labelling whose energy
// is +inf is infeasible. -inf and NaN are never valid costs; models reject them on construction.

#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

namespace gmopt {

using NodeId = std::uint32_t;
using EdgeId = std::uint32_t;
using Label = std::uint32_t;
/// Default energy type. Models and solvers are templated on the value type where it pays (e.g. float messages).
using Energy = double;

inline constexpr NodeId kInvalidNode = std::numeric_limits<NodeId>::max();
inline constexpr EdgeId kInvalidEdge = std::numeric_limits<EdgeId>::max();
inline constexpr Label kInvalidLabel = std::numeric_limits<Label>::max();

/// +inf of the value type: the cost of a forbidden label or label pair.
template <class T = Energy>
constexpr T infinity() noexcept {
  static_assert(std::numeric_limits<T>::has_infinity, "gmopt energy types must have an infinity");
  return std::numeric_limits<T>::infinity();
}

/// True for +inf (the only infinite value a valid cost may take).
template <class T>
constexpr bool is_plus_infinity(T value) noexcept {
  return value == infinity<T>();
}

/// A valid cost is a finite number or +inf; NaN and -inf are not.
template <class T>
bool is_valid_cost(T value) noexcept {
  return !std::isnan(value) && value != -infinity<T>();
}

/// A complete labelling: one label per node, indexed by node id.
using Labeling = std::vector<Label>;

/// One node's value in a partial labelling of a binary model (QPBO, partial optimality).
enum class PartialLabel : std::uint8_t { zero = 0, one = 1, unlabeled = 2 };

using PartialLabeling = std::vector<PartialLabel>;

}  // namespace gmopt
