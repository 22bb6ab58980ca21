// BOP results CSV.

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "data/file_bytes.hpp"
#include "pose/error.hpp"
#include "pose/results.hpp"

namespace pose {
namespace {

std::vector<double> parse_numbers(const std::string& field, std::size_t expected, const std::string& path,
                                  std::size_t line, const char* what) {
  std::istringstream in(field);
  std::vector<double> out;
  std::string tok;
  while (in >> tok) {
    char* end = nullptr;
    const double v = std::strtod(tok.c_str(), &end);
    if (end == nullptr || *end != '\0' || !std::isfinite(v))
      throw DataError(path, "line " + std::to_string(line) + ": " + what + " holds '" + tok.substr(0, 30) + "', not a number");
    out.push_back(v);
  }
  if (out.size() != expected)
    throw DataError(path, "line " + std::to_string(line) + ": " + what + " needs " + std::to_string(expected) +
                              " numbers, has " + std::to_string(out.size()));
  return out;
}

/// An id field: a whole number that fits an int (BOP ids are non-negative).
int parse_id(const std::string& field, const std::string& path, std::size_t line, const char* what) {
  const double v = parse_numbers(field, 1, path, line, what)[0];
  if (!(v >= 0 && v <= 2147483647.0) || v != std::floor(v))
    throw DataError(path, "line " + std::to_string(line) + ": " + what + " must be a whole number from 0 to 2^31 - 1");
  return static_cast<int>(v);
}

}  // namespace

std::vector<Estimate> read_results_csv(const std::string& path) {
  const std::string text = detail::read_file_bytes(path);
  std::istringstream in(text);
  std::string line;
  std::size_t line_no = 0;
  std::vector<Estimate> out;
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    if (line_no == 1) {
      if (line.rfind("scene_id,im_id,obj_id,score,R,t,time", 0) != 0)
        throw DataError(path, "line 1: expected the header scene_id,im_id,obj_id,score,R,t,time");
      continue;
    }
    std::vector<std::string> f;
    std::stringstream ss(line);
    for (std::string cell; std::getline(ss, cell, ',');) f.push_back(cell);
    if (f.size() != 7) throw DataError(path, "line " + std::to_string(line_no) + ": expected 7 fields, found " + std::to_string(f.size()));
    Estimate e;
    e.scene_id = parse_id(f[0], path, line_no, "scene_id");
    e.im_id = parse_id(f[1], path, line_no, "im_id");
    e.obj_id = parse_id(f[2], path, line_no, "obj_id");
    e.score = parse_numbers(f[3], 1, path, line_no, "score")[0];
    const auto R = parse_numbers(f[4], 9, path, line_no, "R");
    const auto t = parse_numbers(f[5], 3, path, line_no, "t");
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) e.pose.R(r, c) = R[static_cast<std::size_t>(3 * r + c)];
    e.pose.t = {t[0], t[1], t[2]};
    e.time_s = parse_numbers(f[6], 1, path, line_no, "time")[0];
    out.push_back(e);
  }
  if (line_no == 0) throw DataError(path, "empty file (no header)");
  return out;
}

void write_results_csv(const std::string& path, const std::vector<Estimate>& estimates, bool header) {
  std::ofstream out(path);
  if (!out) throw DataError(path, "cannot open for writing");
  if (header) out << "scene_id,im_id,obj_id,score,R,t,time\n";
  char buf[64];
  for (const Estimate& e : estimates) {
    out << e.scene_id << ',' << e.im_id << ',' << e.obj_id << ',';
    std::snprintf(buf, sizeof buf, "%.17g", e.score);
    out << buf << ',';
    for (int i = 0; i < 9; ++i) {
      std::snprintf(buf, sizeof buf, "%.17g", e.pose.R(i / 3, i % 3));
      out << (i ? " " : "") << buf;
    }
    out << ',';
    for (int i = 0; i < 3; ++i) {
      std::snprintf(buf, sizeof buf, "%.17g", e.pose.t[i]);
      out << (i ? " " : "") << buf;
    }
    std::snprintf(buf, sizeof buf, "%.17g", e.time_s);
    out << ',' << buf << '\n';
  }
  if (!out) throw DataError(path, "write error");
}

}  // namespace pose
