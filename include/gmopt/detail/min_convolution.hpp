#pragma once
// Min-sum message kernels: out(b) = min_a [ h(a) + theta(a, b) ] for a < la (sender labels), b < lb (receiver).
// h may hold +inf (a forbidden sender label); no kernel ever forms inf - inf. Not API: used by the message-passing
// solvers, and tested against the general O(la * lb) kernel.
//
//   potts               O(la + lb)   theta = 0 if a == b else w (any finite w)
//   truncated_linear    O(max)       theta = w min(|a - b|, c), w >= 0   (two-pass distance transform)
//   truncated_quadratic O(max)       theta = w min((a - b)^2, c), w >= 0 (lower envelope of parabolas, Felzenszwalb
//                                    and Huttenlocher 2012, "Distance transforms of sampled functions")
//   table               O(la * lb)   sender-major table: m[a * lb + b] = theta(a, b)

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <type_traits>

#include "gmopt/core/types.hpp"
#include "gmopt/detail/no_unroll.hpp"

namespace gmopt::detail {

template <class V>
constexpr V kInf = std::numeric_limits<V>::infinity();

/// min of x[0..n), +inf for n == 0. Four independent accumulators shorten the dependency chain (a plain loop is a
/// serial compare chain: compilers do not reorder a floating-point min reduction without -ffast-math). Explicit
/// SSE/AVX reductions were measured slower on the benchmarks (the horizontal step costs more than it saves at the
/// label counts that matter), so this stays scalar.
template <class V>
inline V min_value(const V* x, Label n) {
  V m0 = kInf<V>, m1 = kInf<V>, m2 = kInf<V>, m3 = kInf<V>;
  Label i = 0;
  for (; i + 4 <= n; i += 4) {
    m0 = x[i] < m0 ? x[i] : m0;
    m1 = x[i + 1] < m1 ? x[i + 1] : m1;
    m2 = x[i + 2] < m2 ? x[i + 2] : m2;
    m3 = x[i + 3] < m3 ? x[i + 3] : m3;
  }
  if (i < n) m0 = x[i] < m0 ? x[i] : m0;
  if (i + 1 < n) m1 = x[i + 1] < m1 ? x[i + 1] : m1;
  if (i + 2 < n) m2 = x[i + 2] < m2 ? x[i + 2] : m2;
  m0 = m1 < m0 ? m1 : m0;
  m2 = m3 < m2 ? m3 : m2;
  return m2 < m0 ? m2 : m0;
}

/// t[0] = min of t[0..N): halves folded onto each other, each fold a loop of constant length (vector operations).
template <Label N, class V>
inline void fold_min(V* __restrict t) {
  if constexpr (N > 1) {
    constexpr Label kHalf = N / 2, kOffset = N - kHalf;
    for (Label i = 0; i < kHalf; ++i) t[i] = t[i + kOffset] < t[i] ? t[i + kOffset] : t[i];
    fold_min<kOffset>(t);
  }
}

/// min of x[0..L) for a length known at compile time: a few vector minima and shuffles instead of L scalar ones.
template <Label L, class V>
inline V min_value_fixed(const V* __restrict x) {
  static_assert(L > 0, "compile-time length");
  V t[L];
  for (Label i = 0; i < L; ++i) t[i] = x[i];
  fold_min<L>(t);
  return t[0];
}

/// The first index of the minimum of x[0..n), n >= 1 (0 if every entry is +inf).
template <class V>
inline Label argmin_first(const V* x, Label n) {
  const V m = min_value(x, n);
  for (Label i = 0; i < n; ++i)
    if (x[i] == m) return i;
  return 0;
}

/// General kernel over a sender-major table of V.
template <class V>
inline void min_convolve_table(const V* h, Label la, Label lb, const V* m, V* out) {
  for (Label b = 0; b < lb; ++b) out[b] = kInf<V>;
  for (Label a = 0; a < la; ++a) {
    const V ha = h[a];
    if (ha == kInf<V>) continue;
    const V* row = m + static_cast<std::size_t>(a) * lb;
    for (Label b = 0; b < lb; ++b) {
      const V x = ha + row[b];
      out[b] = x < out[b] ? x : out[b];
    }
  }
}

/// min_a [x(a) + y(a)] over a < n, as 8 independent minima (vector code; one running minimum is a serial chain of
/// n compares, a quarter of the bounded kernel's time on 1cb6's 45 labels). +inf if either is +inf everywhere.
template <class V>
inline V min_of_sums(const V* x, const V* y, Label n) {
  V part[8] = {kInf<V>, kInf<V>, kInf<V>, kInf<V>, kInf<V>, kInf<V>, kInf<V>, kInf<V>};
  Label a0 = 0;
  for (; a0 + 8 <= n; a0 += 8) {
    const V* xb = x + a0;  // pointers, not x[a0 + j]: 32-bit index arithmetic may wrap, which keeps it scalar
    const V* yb = y + a0;
    for (Label j = 0; j < 8; ++j) {
      const V s = xb[j] + yb[j];
      part[j] = s < part[j] ? s : part[j];
    }
  }
  for (; a0 < n; ++a0) {
    const V s = x[a0] + y[a0];
    part[0] = s < part[0] ? s : part[0];
  }
  return min_value_fixed<8>(part);
}

/// The general kernel over a receiver-major table (mt[b * la + a] = t(a, b)): out(b) = min_a [h(a) + t(a, b)] as a
/// reduction over contiguous sender labels. For receivers with few labels and senders with many, where the
/// sender-major kernel's rows are too short to vectorise.
template <class V>
inline void min_convolve_table_receiver_major(const V* h, Label la, Label lb, const V* mt, V* out) {
  for (Label b = 0; b < lb; ++b) out[b] = min_of_sums(h, mt + static_cast<std::size_t>(b) * la, la);
}

/// The general kernel with the table's row bounds, lo(a) = min_b t(a, b) and hi(a) = max_b t(a, b) (TRW-S keeps
/// them with its converted tables): U = min_a [h(a) + hi(a)] bounds every output entry from above (the row that
/// attains U is always read), so a sender label with h(a) + lo(a) > U cannot lower any entry and its row is not
/// read. Exact in floating point: rounding is monotone, so h + t <= h + hi and h + t >= h + lo hold for the rounded
/// sums too.
template <class V>
inline void min_convolve_table_bounded(const V* h, Label la, Label lb, const V* m, const V* lo, const V* hi, V* out) {
  // h(a) = +inf gives +inf (hi is never -inf).
  const V bound = min_of_sums(h, hi, la);
  for (Label b = 0; b < lb; ++b) out[b] = kInf<V>;
  // The rows to read, listed without branches (most rows are skipped, in no predictable pattern: 80 % on 1cb6),
  // a block of sender labels at a time.
  constexpr Label kBlock = 64;
  Label keep[kBlock];
  for (Label first = 0; first < la; first += kBlock) {
    const Label last = std::min(la, first + kBlock);
    Label kept = 0;
    for (Label a = first; a < last; ++a) {
      keep[kept] = a;
      kept += (h[a] != kInf<V>) & !(h[a] + lo[a] > bound);
    }
    for (Label k = 0; k < kept; ++k) {
      const Label a = keep[k];
      const V ha = h[a];
      const V* __restrict row = m + static_cast<std::size_t>(a) * lb;
      V* __restrict o = out;
      for (Label b = 0; b < lb; ++b) {
        const V x = ha + row[b];
        o[b] = x < o[b] ? x : o[b];
      }
    }
  }
}

template <class V>
inline void min_convolve_potts(const V* h, Label la, Label lb, V w, V* out) {
  if (w >= V(0)) {
    // min over a != b of h(a) + w >= min_a h(a) + w, and for a == b the term is h(b) itself.
    const V far = min_value(h, la) + w;
    const Label common = std::min(la, lb);
    for (Label b = 0; b < common; ++b) out[b] = h[b] < far ? h[b] : far;
    for (Label b = common; b < lb; ++b) out[b] = far;
    return;
  }
  // Negative weight: the off-diagonal minimum must exclude a == b, so keep the two smallest values.
  V m1 = kInf<V>, m2 = kInf<V>;
  Label i1 = kInvalidLabel;
  for (Label a = 0; a < la; ++a) {
    const V x = h[a];
    if (x < m1) {
      m2 = m1;
      m1 = x;
      i1 = a;
    } else if (x < m2) {
      m2 = x;
    }
  }
  const V far1 = m1 + w, far2 = m2 + w;  // inf + w stays inf for finite w
  for (Label b = 0; b < lb; ++b) {
    const V self = b < la ? h[b] : kInf<V>;
    const V far = b == i1 ? far2 : far1;
    out[b] = self < far ? self : far;
  }
}

/// `scratch` needs la + 2 * lb entries.
/// Short truncations (few distances |a - b| < c) take an explicit window, vectorisable over b; long ones the
/// two-pass distance transform, whose passes are serial chains of add and min.
template <class V>
inline void min_convolve_truncated_linear(const V* h, Label la, Label lb, V w, V c, V* out, V* scratch) {
  const V mn = min_value(h, la);
  const V cap = c != kInf<V> ? mn + w * c : kInf<V>;
  // Distances d with w * d < w * c, i.e. d < c, are the ones the truncation does not flatten.
  const double span = c != kInf<V> ? std::ceil(static_cast<double>(c)) - 1 : static_cast<double>(std::max(la, lb));
  const Label reach = static_cast<Label>(std::clamp(span, 0.0, static_cast<double>(std::max(la, lb))));
  if (2 * reach + 1 <= 8 || reach < std::max(la, lb) / 4) {
    // Padded copy: hp[b + reach] = h(b), +inf outside [0, la).
    V* hp = scratch;
    const Label padded = lb + 2 * reach;
    for (Label i = 0; i < padded; ++i) {
      const long a = static_cast<long>(i) - static_cast<long>(reach);
      hp[i] = (a >= 0 && a < static_cast<long>(la)) ? h[a] : kInf<V>;
    }
    for (Label b = 0; b < lb; ++b) out[b] = hp[b + reach] < cap ? hp[b + reach] : cap;
    for (Label d = 1; d <= reach; ++d) {
      const V cost = w * static_cast<V>(d);
      const V* left = hp + reach - d;   // h(b - d)
      const V* right = hp + reach + d;  // h(b + d)
      for (Label b = 0; b < lb; ++b) {
        const V x = (left[b] < right[b] ? left[b] : right[b]) + cost;
        out[b] = x < out[b] ? x : out[b];
      }
    }
    return;
  }
  const Label k = std::max(la, lb);
  for (Label a = 0; a < k; ++a) scratch[a] = a < la ? h[a] : kInf<V>;
  for (Label a = 1; a < k; ++a) scratch[a] = std::min(scratch[a], scratch[a - 1] + w);
  for (Label a = k - 1; a-- > 0;) scratch[a] = std::min(scratch[a], scratch[a + 1] + w);
  for (Label b = 0; b < lb; ++b) out[b] = std::min(scratch[b], cap);
}

/// Truncated linear for a label count L known at compile time on both sides, fused with the normalisation:
/// out(b) = min_a [ h(a) + theta(a, b) ] - min_a h(a), and returns min_a h(a), which is the minimum of the
/// unnormalised output (theta(a, a) = 0 and theta >= 0; exact in floating point, as x + cost >= x for cost >= 0).
/// If every h(a) is +inf it returns +inf and leaves out alone.
/// `hp` points at h(0) inside a buffer whose L entries before and L entries after h are +inf (the caller keeps
/// those pads; they are never written), so every shifted window h(b - d), h(b + d) is a plain fixed-length load
/// and the loop over b is a vector loop whatever the truncation: O(L * reach) in vector operations, against the
/// serial add-min chains of the two-pass transform. (`GMOPT_DETAIL_NO_UNROLL`: GCC otherwise unrolls these short
/// loops completely before vectorising, into scalar code.)
template <Label L, class V>
inline V min_convolve_truncated_linear_fixed(const V* __restrict hp, V w, V c, V* __restrict out) {
  static_assert(L > 0, "compile-time label count");
  const V mn = min_value_fixed<L>(hp);
  if (mn == kInf<V>) return mn;
  const V cap = c != kInf<V> ? mn + w * c : kInf<V>;
  // d with d < c is not flattened by the truncation (same window as min_convolve_truncated_linear).
  const Label reach = !(c < static_cast<V>(L)) ? L - 1 : (c > V(1) ? static_cast<Label>(std::ceil(c)) - 1 : 0);
  V acc[L];  // local: the compiler knows no store touches hp
GMOPT_DETAIL_NO_UNROLL
  for (Label b = 0; b < L; ++b) acc[b] = hp[b] < cap ? hp[b] : cap;
  for (Label d = 1; d <= reach; ++d) {
    const V cost = w * static_cast<V>(d);
    const V* __restrict left = hp - d;   // h(b - d)
    const V* __restrict right = hp + d;  // h(b + d)
GMOPT_DETAIL_NO_UNROLL
    for (Label b = 0; b < L; ++b) {
      const V l = left[b], r = right[b];
      const V x = (l < r ? l : r) + cost;
      acc[b] = x < acc[b] ? x : acc[b];
    }
  }
GMOPT_DETAIL_NO_UNROLL
  for (Label b = 0; b < L; ++b) out[b] = acc[b] - mn;
  return mn;
}

/// `iscratch` and `zscratch` need max(la, lb) + 1 entries.
template <class V>
inline void min_convolve_truncated_quadratic(const V* h, Label la, Label lb, V w, V c, V* out, Label* iscratch,
                                             double* zscratch) {
  V mn = kInf<V>;
  for (Label a = 0; a < la; ++a) mn = std::min(mn, h[a]);
  if (mn == kInf<V>) {
    std::fill(out, out + lb, kInf<V>);
    return;
  }
  if (w == V(0)) {
    std::fill(out, out + lb, mn);
    return;
  }
  // Lower envelope of the parabolas q_a(b) = h(a) + w (b - a)^2 over the finite h(a); vertex a_k holds on
  // [z_k, z_{k+1}). Intersections in double: they are comparisons of label positions, not costs.
  Label* v = iscratch;
  double* z = zscratch;
  std::size_t k = 0;
  bool any = false;
  const double wd = static_cast<double>(w);
  for (Label a = 0; a < la; ++a) {
    if (h[a] == kInf<V>) continue;
    if (!any) {
      v[0] = a;
      z[0] = -std::numeric_limits<double>::infinity();
      z[1] = std::numeric_limits<double>::infinity();
      any = true;
      continue;
    }
    // Pop the parabolas the new one hides; z[0] = -inf stops the loop at the first.
    double s;
    for (;;) {
      const double q = v[k];
      s = ((static_cast<double>(h[a]) + wd * a * a) - (static_cast<double>(h[v[k]]) + wd * q * q)) / (2 * wd * (a - q));
      if (s <= z[k] && k > 0) {
        --k;
      } else {
        break;
      }
    }
    ++k;
    v[k] = a;
    z[k] = s;
    z[k + 1] = std::numeric_limits<double>::infinity();
  }
  std::size_t j = 0;
  const V cap = c != kInf<V> ? mn + w * c : kInf<V>;
  for (Label b = 0; b < lb; ++b) {
    while (z[j + 1] < static_cast<double>(b)) ++j;
    const V d = static_cast<V>(b) - static_cast<V>(v[j]);
    const V x = h[v[j]] + w * d * d;
    out[b] = std::min(x, cap);
  }
}

}  // namespace gmopt::detail
