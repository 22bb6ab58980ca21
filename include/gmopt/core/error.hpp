#pragma once
// Exceptions thrown by gmopt. Bad input from the caller (a size mismatch, a label out of range, a self-loop, a NaN
// cost) throws ModelError; a malformed file throws ParseError naming the file and, where it applies, the line.
// gmopt never prints, never calls exit().

#include <cstddef>
#include <stdexcept>
#include <string>

namespace gmopt {

/// Invalid model or argument supplied by the caller.
class ModelError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

/// Malformed or unreadable input file. what() reads "FILE:LINE: message" (or "FILE: message" without a line).
class ParseError : public std::runtime_error {
 public:
  ParseError(std::string file, std::size_t line, const std::string& message)
      : std::runtime_error(format(file, line, message)), file_(std::move(file)), line_(line) {}

  const std::string& file() const noexcept { return file_; }
  /// 1-based line number, 0 when the error is not tied to a line.
  std::size_t line() const noexcept { return line_; }

 private:
  static std::string format(const std::string& file, std::size_t line, const std::string& message) {
    return line > 0 ? file + ":" + std::to_string(line) + ": " + message : file + ": " + message;
  }
  std::string file_;
  std::size_t line_;
};

}  // namespace gmopt
