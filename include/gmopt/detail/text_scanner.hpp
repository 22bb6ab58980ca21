#pragma once
// Whitespace-separated token scanner with line numbers, for the text formats. Bounds-safe: it only ever looks at
// the string it was given. Not API.

#include <charconv>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <system_error>
#include <type_traits>
#include <utility>

#include "gmopt/core/error.hpp"

namespace gmopt::detail {

class TextScanner {
 public:
  TextScanner(std::string_view text, std::string file) : text_(text), file_(std::move(file)) {}

  /// Next token, or an empty view at the end of the text. line() is the token's line afterwards.
  std::string_view next() {
    skip_space();
    token_line_ = line_;
    const std::size_t begin = pos_;
    while (pos_ < text_.size() && !is_space(text_[pos_])) ++pos_;
    return text_.substr(begin, pos_ - begin);
  }

  bool at_end() {
    skip_space();
    return pos_ >= text_.size();
  }

  // The expect_* functions take `what`, a description of the expected item, as a string or as a callable that
  // returns one; the callable runs only on failure, so hot parsing loops never build messages.

  /// Next token that must exist.
  template <class What>
  std::string_view expect(const What& what) {
    std::string_view t = next();
    if (t.empty()) fail("unexpected end of file, expected " + describe(what));
    return t;
  }

  /// A non-negative integer token no larger than max_value.
  template <class What>
  std::uint64_t expect_uint(const What& what, std::uint64_t max_value = std::numeric_limits<std::uint64_t>::max()) {
    const std::string_view t = expect(what);
    std::uint64_t v = 0;
    const auto [p, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
    if (ec == std::errc::result_out_of_range || (ec == std::errc() && p == t.data() + t.size() && v > max_value))
      fail("expected " + describe(what) + " (at most " + std::to_string(max_value) + "), got '" + clip(t) + "'");
    if (ec != std::errc() || p != t.data() + t.size())
      fail("expected " + describe(what) + " (an integer >= 0), got '" + clip(t) + "'");
    return v;
  }

  /// A real-number token; "inf", "-inf", "infinity" are accepted, NaN is rejected.
  template <class What>
  double expect_double(const What& what) {
    std::string_view t = expect(what);
    if (const auto fast = small_integer(t)) return *fast;
    std::string_view body = t;
    if (!body.empty() && body.front() == '+') body.remove_prefix(1);
    double v = 0;
    const auto [p, ec] = std::from_chars(body.data(), body.data() + body.size(), v);
    if (ec == std::errc::result_out_of_range) {
      // Underflow to a subnormal or zero, or overflow: std::from_chars reports both; strtod semantics are wanted.
      v = std::strtod(std::string(body).c_str(), nullptr);
    } else if (ec != std::errc() || p != body.data() + body.size() || body.empty()) {
      fail("expected " + describe(what) + " (a number), got '" + clip(t) + "'");
    }
    if (std::isnan(v)) fail(describe(what) + " is NaN");
    return v;
  }

  [[noreturn]] void fail(const std::string& message) const { throw ParseError(file_, token_line_, message); }
  [[noreturn]] void fail_at_line(std::size_t line, const std::string& message) const { throw ParseError(file_, line, message); }

  std::size_t line() const noexcept { return token_line_; }
  std::size_t remaining_bytes() const noexcept { return text_.size() - pos_; }
  const std::string& file() const noexcept { return file_; }

 private:
  static std::string describe(const std::string& what) { return what; }
  static std::string describe(const char* what) { return what; }
  template <class F, class = std::enable_if_t<std::is_invocable_v<const F&>>>
  static std::string describe(const F& what) {
    return what();
  }

  /// Tokens like "-20" or "0" (many model files hold integer costs) parse exactly without std::from_chars.
  static std::optional<double> small_integer(std::string_view t) {
    std::size_t i = 0;
    const bool negative = !t.empty() && t[0] == '-';
    if (negative || (!t.empty() && t[0] == '+')) i = 1;
    if (i == t.size() || t.size() - i > 15) return std::nullopt;
    std::int64_t v = 0;
    for (; i < t.size(); ++i) {
      const char c = t[i];
      if (c < '0' || c > '9') return std::nullopt;
      v = v * 10 + (c - '0');
    }
    return negative ? -static_cast<double>(v) : static_cast<double>(v);
  }

  static bool is_space(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f' || c == '\v'; }
  static std::string clip(std::string_view t) {
    std::string s(t.substr(0, 40));
    for (char& c : s)
      if (static_cast<unsigned char>(c) < 32 || static_cast<unsigned char>(c) > 126) c = '?';
    return t.size() > 40 ? s + "..." : s;
  }
  void skip_space() {
    while (pos_ < text_.size() && is_space(text_[pos_])) {
      if (text_[pos_] == '\n') ++line_;
      ++pos_;
    }
  }

  std::string_view text_;
  std::string file_;
  std::size_t pos_ = 0;
  std::size_t line_ = 1;
  std::size_t token_line_ = 1;
};

}  // namespace gmopt::detail
