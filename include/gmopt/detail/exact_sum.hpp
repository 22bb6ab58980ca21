#pragma once
// An exact sum of floating-point values: every finite value of T is an integer multiple of T's smallest subnormal,
// 2^low, so a sum of them is an integer times 2^low, kept here in base-2^32 limbs (a superaccumulator). Adding and
// removing a value is exact and costs three limb updates; rounding back to T happens only when asked. It makes the
// reference solver's running energy independent of the order of its updates: a cost of 1e20 added and removed again
// leaves the small costs as they were, where a long double sum would have lost them.
//
// Infinities are counted apart (+inf and -inf separately), so the sum is +inf while any +inf term is in it.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <type_traits>

namespace gmopt::detail {

template <class T>
class ExactSum {
  static_assert(std::is_floating_point_v<T>, "ExactSum sums floating-point values");
  static constexpr int kDigits = std::numeric_limits<T>::digits;
  static_assert(kDigits <= 64, "the mantissa must fit 64 bits");
  /// Bit 0 of limb 0 weighs 2^kLow, the smallest subnormal of T.
  static constexpr int kLow = std::numeric_limits<T>::min_exponent - kDigits;
  /// Limbs up to 2^max_exponent, three more for the mantissa's spill and the carries of up to 2^60 terms.
  static constexpr int kLimbs = (std::numeric_limits<T>::max_exponent - kLow) / 32 + 5;
  static constexpr std::int64_t kMask = 0xffffffffLL;

 public:
  ExactSum() { limb_.fill(0); }

  /// Adds (sign > 0) or removes (sign < 0) v. NaN must be filtered by the caller.
  void add(T v, int sign = 1) {
    if (v == 0) return;
    if (std::isinf(v)) {
      (v > 0 ? plus_inf_ : minus_inf_) += sign > 0 ? 1 : -1;  // removing a +inf term is not adding -inf
      return;
    }
    if (v < 0) {
      v = -v;
      sign = -sign;
    }
    std::uint64_t mantissa = 0;
    int bit = 0;  // v = mantissa x 2^(kLow + bit)
    split(v, mantissa, bit);
    const auto k = static_cast<std::size_t>(bit / 32);
    const int shift = bit % 32;
    const std::uint64_t lo = (mantissa & 0xffffffffULL) << shift, hi = (mantissa >> 32) << shift;
    const std::int64_t s = sign > 0 ? 1 : -1;
    limb_[k] += s * static_cast<std::int64_t>(lo & 0xffffffffULL);
    limb_[k + 1] += s * static_cast<std::int64_t>((lo >> 32) + (hi & 0xffffffffULL));
    limb_[k + 2] += s * static_cast<std::int64_t>(hi >> 32);
    if (k < first_) first_ = k;
    if (k + 2 > last_) last_ = k + 2;
    // Each update adds less than 2^33 to a limb: normalising every 2^28 updates keeps every limb far from overflow.
    if (++pending_ == (std::uint64_t{1} << 28)) normalise();
  }

  void clear() {
    for (std::size_t i = first_; i <= last_ && i < limb_.size(); ++i) limb_[i] = 0;
    first_ = kSize;
    last_ = 0;
    plus_inf_ = minus_inf_ = 0;
    pending_ = 0;
  }

  bool has_plus_infinity() const { return plus_inf_ > 0; }

  /// The sum rounded to T (+inf or -inf while an infinite term is in it, NaN when both are).
  T value() const {
    if (plus_inf_ > 0 && minus_inf_ > 0) return std::numeric_limits<T>::quiet_NaN();
    if (plus_inf_ > 0) return std::numeric_limits<T>::infinity();
    if (minus_inf_ > 0) return -std::numeric_limits<T>::infinity();
    return finite_difference(nullptr);
  }

  /// The sign of this sum minus other's, exactly: -1, 0 or 1 (finite parts only; the caller compares infinities).
  /// Not for concurrent use of one object: the comparison works in the object's own scratch limbs.
  int compare(const ExactSum& other) const {
    const T d = finite_difference(&other);
    return d < 0 ? -1 : (d > 0 ? 1 : 0);
  }
  /// This sum minus other's, finite parts, rounded to T; 0 exactly when they are equal.
  T minus(const ExactSum& other) const { return finite_difference(&other); }

 private:
  /// v > 0 finite as an integer mantissa times 2^(kLow + bit), bit >= 0. float and double from their bits (this is
  /// the hot part of add()), other types through frexp.
  static void split(T v, std::uint64_t& mantissa, int& bit) {
    if constexpr (std::numeric_limits<T>::is_iec559 && (sizeof(T) == 8 || sizeof(T) == 4)) {
      using Bits = std::conditional_t<sizeof(T) == 8, std::uint64_t, std::uint32_t>;
      Bits b = 0;
      std::memcpy(&b, &v, sizeof b);
      constexpr int kFraction = kDigits - 1;
      const auto fraction = static_cast<std::uint64_t>(b & ((Bits{1} << kFraction) - 1));
      const int biased = static_cast<int>(b >> kFraction);  // the sign bit is 0
      // A normal number has the hidden bit and weighs 2^(biased - 1) in units of the smallest subnormal; a subnormal
      // (biased 0) weighs 2^0.
      mantissa = biased ? fraction | (std::uint64_t{1} << kFraction) : fraction;
      bit = biased ? biased - 1 : 0;
    } else {
      int e = 0;
      const T f = std::frexp(v, &e);  // v = f 2^e, f in [0.5, 1)
      mantissa = static_cast<std::uint64_t>(std::ldexp(f, kDigits));
      bit = e - kDigits - kLow;
      if (bit < 0) {  // a subnormal: its low bits are zero
        mantissa >>= -bit;
        bit = 0;
      }
    }
  }

  /// Carries every limb into [0, 2^32) but the last one touched, which keeps the sign.
  void normalise() {
    if (first_ <= last_) carry_up(&limb_[first_], last_ - first_ + 1);
    pending_ = 0;
  }

  /// Every limb but the last into [0, 2^32), its excess carried into the next; the last keeps the sign.
  static void carry_up(std::int64_t* limbs, std::size_t count) {
    std::int64_t carry = 0;
    for (std::size_t j = 0; j + 1 < count; ++j) {
      const std::int64_t v = limbs[j] + carry;
      limbs[j] = v & kMask;
      carry = (v - limbs[j]) / (kMask + 1);
    }
    limbs[count - 1] += carry;
  }

  /// (this - other) rounded to T, or this alone when other is null: the difference is normalised in scratch limbs,
  /// then read from its top limb down in long double, whose 64 bits hold every digit that can reach T's rounding.
  T finite_difference(const ExactSum* other) const {
    std::size_t first = first_, last = last_;
    if (other) {
      first = std::min(first, other->first_);
      last = std::max(last, other->last_);
    }
    if (first > last) return T(0);
    const std::size_t count = last - first + 1;
    for (std::size_t i = first; i <= last; ++i) {
      std::int64_t v = 0;
      if (i >= first_ && i <= last_) v += limb_[i];
      if (other && i >= other->first_ && i <= other->last_) v -= other->limb_[i];
      scratch_[i - first] = v;
    }
    carry_up(scratch_.data(), count);
    // A negative top limb: negate the whole number, so that its digits are read as a magnitude.
    const bool negative = scratch_[count - 1] < 0;
    if (negative) {
      std::int64_t borrow = 0;
      for (std::size_t j = 0; j + 1 < count; ++j) {
        const std::int64_t v = -scratch_[j] - borrow;
        scratch_[j] = v & kMask;
        borrow = (scratch_[j] - v) / (kMask + 1);
      }
      scratch_[count - 1] = -scratch_[count - 1] - borrow;
    }
    // The highest nonzero limb and the two below it hold at least 65 bits of the magnitude: enough for T's
    // rounding to within a unit in its last place; the sign and zero are exact.
    std::size_t top = count;
    while (top > 0 && scratch_[top - 1] == 0) --top;
    if (top == 0) return T(0);
    long double acc = 0;
    for (std::size_t j = top; j-- > (top > 3 ? top - 3 : 0);)
      acc += std::ldexp(static_cast<long double>(scratch_[j]), static_cast<int>(32 * (first + j)) + kLow);
    const T r = static_cast<T>(acc);
    return negative ? -r : r;
  }

  static constexpr std::size_t kSize = static_cast<std::size_t>(kLimbs);
  std::array<std::int64_t, kSize> limb_;
  std::size_t first_ = kSize, last_ = 0;  ///< the limbs touched (none: first_ > last_)
  std::int64_t plus_inf_ = 0, minus_inf_ = 0;
  std::uint64_t pending_ = 0;
  mutable std::array<std::int64_t, kSize> scratch_;
};

}  // namespace gmopt::detail
