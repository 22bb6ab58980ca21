#pragma once
// Whole-file reading for the readers (internal).

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>

#include "pose/error.hpp"

namespace pose::detail {

inline std::string read_file_bytes(const std::string& path) {
  errno = 0;
  std::ifstream in(path, std::ios::binary);
  if (!in) throw DataError(path, std::string("cannot open: ") + (errno ? std::strerror(errno) : "unknown error"));
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw DataError(path, "read error");
  return ss.str();
}

}  // namespace pose::detail
