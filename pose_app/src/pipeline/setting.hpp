#pragma once
// One NAME=VALUE setting of a parameter struct (internal): the command line's --crf and --ransac. Each setter
// throws std::invalid_argument naming the option, the setting and what its value should be.

#include <cmath>
#include <cstdio>
#include <cstddef>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

namespace pose::detail {

struct Setting {
  std::string option;  ///< "--crf", for messages
  std::string name, value;

  Setting(std::string opt, const std::string& assignment) : option(std::move(opt)) {
    const std::size_t eq = assignment.find('=');
    if (eq == std::string::npos || eq == 0)
      throw std::invalid_argument(option + ": '" + assignment + "' is not NAME=VALUE");
    name = assignment.substr(0, eq);
    value = assignment.substr(eq + 1);
  }

  std::invalid_argument bad(const std::string& what) const {
    return std::invalid_argument(option + " " + name + ": '" + value + "' is not " + what);
  }
  std::invalid_argument unknown(const std::string& where) const {
    return std::invalid_argument(option + ": no parameter named '" + name + "' (see " + where + ")");
  }

  /// A finite number >= 0.
  template <class Real>
  void set_real(Real& field) const {
    std::size_t used = 0;
    double v = 0;
    try {
      v = std::stod(value, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    // Finite in the field's own type too (1e50 is not a float).
    if (used == 0 || used != value.size() || !std::isfinite(v) || v < 0 ||
        v > static_cast<double>(std::numeric_limits<Real>::max()))
      throw bad("a finite number >= 0");
    field = static_cast<Real>(v);
  }
  /// A finite number in [lo, hi].
  template <class Real>
  void set_real_in(Real& field, double lo, double hi) const {
    Real v{};
    set_real(v);
    if (!(static_cast<double>(v) >= lo && static_cast<double>(v) <= hi))
    {
      char range[64];
      std::snprintf(range, sizeof range, "a number from %g to %g", lo, hi);
      throw bad(range);
    }
    field = v;
  }
  /// An integer >= 0 that fits the field.
  template <class Count>
  void set_count(Count& field) const {
    std::size_t used = 0;
    unsigned long long v = 0;
    try {
      v = value.empty() || value[0] == '-' ? 0 : std::stoull(value, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != value.size() || v > static_cast<unsigned long long>(std::numeric_limits<Count>::max()))
      throw bad("a count (an integer >= 0)");
    field = static_cast<Count>(v);
  }
  void set_flag(bool& field) const {
    if (value == "true" || value == "1") field = true;
    else if (value == "false" || value == "0") field = false;
    else throw bad("true or false");
  }
};

}  // namespace pose::detail
