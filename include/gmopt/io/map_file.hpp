#pragma once
// The UAI `.MAP` labelling format: the word "MAP", then n and the n labels (0-based). The header word may also be
// "MPE" (UAI 2012's name) or absent. Labels are checked against a model's label counts when one is given.

#include <cstddef>
#include <cstdint>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "gmopt/core/error.hpp"
#include "gmopt/core/types.hpp"
#include "gmopt/detail/text_scanner.hpp"
#include "gmopt/io/file_text.hpp"

namespace gmopt {

inline Labeling parse_map_labeling(std::string_view text, const std::string& name) {
  detail::TextScanner in(text, name);
  detail::TextScanner probe(text, name);
  const std::string_view head = probe.next();
  if (head == "MAP" || head == "MPE") (void)in.next();
  const std::uint64_t n = in.expect_uint("the number of variables", in.remaining_bytes() / 2 + 1);
  Labeling x(n);
  for (std::uint64_t i = 0; i < n; ++i)
    x[i] = static_cast<Label>(in.expect_uint([&] { return "the label of variable " + std::to_string(i); }, kInvalidLabel - 1));
  if (!in.at_end()) {
    (void)in.next();
    in.fail("unexpected text after " + std::to_string(n) + " labels");
  }
  return x;
}

inline Labeling read_map_labeling(const std::string& path) { return parse_map_labeling(read_text_file(path), path); }

inline std::string format_map_labeling(const Labeling& x) {
  std::ostringstream os;
  os << "MAP\n" << x.size();
  for (Label l : x) os << " " << l;
  os << "\n";
  return os.str();
}

inline void write_map_labeling(const std::string& path, const Labeling& x) { write_text_file(path, format_map_labeling(x)); }

}  // namespace gmopt
