#pragma once
// Reading and writing whole text files, gzip-compressed or not (zlib detects compression by content, not by name).
// Needs zlib: link ZLIB::ZLIB (the gmopt::gmopt target does).

#include <zlib.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>

#include "gmopt/core/error.hpp"

namespace gmopt {

/// A guess of the decompressed size, to reserve memory once: the gzip trailer's ISIZE (size mod 2^32) for gzip
/// files, the file size otherwise; 0 when unknown. Only a hint: reading never trusts it.
inline std::size_t expected_size(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) return 0;  // a pipe, a device: no size to trust
  std::ifstream f(path, std::ios::binary | std::ios::ate);
  if (!f) return 0;
  const std::streamoff size = f.tellg();
  if (size < 18) return static_cast<std::size_t>(std::max<std::streamoff>(size, 0));
  unsigned char head[2] = {0, 0}, tail[4] = {0, 0, 0, 0};
  f.seekg(0);
  f.read(reinterpret_cast<char*>(head), 2);
  if (head[0] != 0x1f || head[1] != 0x8b) return static_cast<std::size_t>(size);
  f.seekg(size - 4);
  f.read(reinterpret_cast<char*>(tail), 4);
  const std::size_t isize = tail[0] | (tail[1] << 8) | (tail[2] << 16) | (static_cast<std::size_t>(tail[3]) << 24);
  // Deflate expands at most about 1032:1, so a larger ISIZE is corrupt: never reserve on its word alone.
  return std::min<std::size_t>(isize, static_cast<std::size_t>(size) * 1032);
}

/// The whole content of `path`, decompressed if it is gzip. Throws ParseError naming the file when it cannot be
/// opened or its compressed stream is corrupt or truncated.
inline std::string read_text_file(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw ParseError(path, 0, "cannot open: is a directory");
  errno = 0;
  gzFile f = gzopen(path.c_str(), "rb");
  if (f == nullptr) {
    throw ParseError(path, 0, std::string("cannot open: ") + (errno != 0 ? std::strerror(errno) : "out of memory"));
  }
  std::string out;
  out.reserve(expected_size(path));
  char buffer[1 << 16];
  for (;;) {
    const int got = gzread(f, buffer, sizeof buffer);
    if (got < 0) {
      int code = 0;
      const std::string msg = gzerror(f, &code);
      gzclose(f);
      throw ParseError(path, 0, (code == Z_DATA_ERROR ? "corrupt compressed data: " : "read error: ") + msg);
    }
    if (got == 0) break;
    out.append(buffer, static_cast<std::size_t>(got));
  }
  int code = 0;
  const char* msg = gzerror(f, &code);
  if (code != Z_OK) {  // Z_BUF_ERROR here means the compressed stream ended early
    const std::string m = code == Z_BUF_ERROR ? "truncated compressed data" : std::string("corrupt compressed data: ") + msg;
    gzclose(f);
    throw ParseError(path, 0, m);
  }
  if (gzclose(f) != Z_OK) throw ParseError(path, 0, "corrupt or truncated compressed data");
  return out;
}

/// Writes `text` to `path`, gzip-compressed when the name ends in ".gz".
inline void write_text_file(const std::string& path, const std::string& text) {
  const bool gz = path.size() >= 3 && path.compare(path.size() - 3, 3, ".gz") == 0;
  errno = 0;
  gzFile f = gzopen(path.c_str(), gz ? "wb9" : "wbT");  // "T": transparent, plain output
  if (f == nullptr) throw ParseError(path, 0, std::string("cannot open for writing: ") + std::strerror(errno));
  std::size_t done = 0;
  while (done < text.size()) {
    const unsigned chunk = static_cast<unsigned>(std::min<std::size_t>(text.size() - done, 1u << 30));
    const int wrote = gzwrite(f, text.data() + done, chunk);
    if (wrote <= 0) {
      gzclose(f);
      throw ParseError(path, 0, "write error");
    }
    done += static_cast<std::size_t>(wrote);
  }
  if (gzclose(f) != Z_OK) throw ParseError(path, 0, "write error on close");
}

}  // namespace gmopt
