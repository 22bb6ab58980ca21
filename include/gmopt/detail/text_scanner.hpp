#pragma once
// Whitespace-separated token scanner with line numbers, for the text formats. Bounds-safe: it only ever looks at
// the string it was given. Not API.

#include <charconv>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <string>
#include <string_view>
#include <system_error>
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

  /// Next token that must exist; `what` describes what was expected.
  std::string_view expect(const std::string& what) {
    std::string_view t = next();
    if (t.empty()) fail("unexpected end of file, expected " + what);
    return t;
  }

  /// A non-negative integer token no larger than max_value.
  std::uint64_t expect_uint(const std::string& what, std::uint64_t max_value = std::numeric_limits<std::uint64_t>::max()) {
    const std::string_view t = expect(what);
    std::uint64_t v = 0;
    const auto [p, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
    if (ec == std::errc::result_out_of_range || (ec == std::errc() && p == t.data() + t.size() && v > max_value))
      fail("expected " + what + " (at most " + std::to_string(max_value) + "), got '" + clip(t) + "'");
    if (ec != std::errc() || p != t.data() + t.size()) fail("expected " + what + " (an integer >= 0), got '" + clip(t) + "'");
    return v;
  }

  /// A real-number token; "inf", "-inf", "infinity" are accepted, NaN is rejected.
  double expect_double(const std::string& what) {
    std::string_view t = expect(what);
    std::string_view body = t;
    if (!body.empty() && body.front() == '+') body.remove_prefix(1);
    double v = 0;
    const auto [p, ec] = std::from_chars(body.data(), body.data() + body.size(), v);
    if (ec == std::errc::result_out_of_range) {
      // Underflow to a subnormal or zero, or overflow: std::from_chars reports both; strtod semantics are wanted.
      v = std::strtod(std::string(body).c_str(), nullptr);
    } else if (ec != std::errc() || p != body.data() + body.size() || body.empty()) {
      fail("expected " + what + " (a number), got '" + clip(t) + "'");
    }
    if (std::isnan(v)) fail(what + " is NaN");
    return v;
  }

  [[noreturn]] void fail(const std::string& message) const { throw ParseError(file_, token_line_, message); }
  [[noreturn]] void fail_at_line(std::size_t line, const std::string& message) const { throw ParseError(file_, line, message); }

  std::size_t line() const noexcept { return token_line_; }
  std::size_t remaining_bytes() const noexcept { return text_.size() - pos_; }
  const std::string& file() const noexcept { return file_; }

 private:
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
