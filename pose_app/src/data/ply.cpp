// PLY reader: header, then vertex and face elements in ASCII or binary little-endian; other elements are skipped.

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cstdlib>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include "data/file_bytes.hpp"
#include "pose/error.hpp"
#include "pose/mesh.hpp"

namespace pose {
namespace {

enum class Type { i8, u8, i16, u16, i32, u32, f32, f64 };

bool parse_type(std::string_view s, Type& t) {
  if (s == "char" || s == "int8") t = Type::i8;
  else if (s == "uchar" || s == "uint8") t = Type::u8;
  else if (s == "short" || s == "int16") t = Type::i16;
  else if (s == "ushort" || s == "uint16") t = Type::u16;
  else if (s == "int" || s == "int32") t = Type::i32;
  else if (s == "uint" || s == "uint32") t = Type::u32;
  else if (s == "float" || s == "float32") t = Type::f32;
  else if (s == "double" || s == "float64") t = Type::f64;
  else return false;
  return true;
}

std::size_t type_size(Type t) {
  switch (t) {
    case Type::i8: case Type::u8: return 1;
    case Type::i16: case Type::u16: return 2;
    case Type::i32: case Type::u32: case Type::f32: return 4;
    case Type::f64: return 8;
  }
  return 0;
}

struct Property {
  std::string name;
  Type type = Type::f32;
  bool is_list = false;
  Type count_type = Type::u8;
};

struct Element {
  std::string name;
  std::size_t count = 0;
  std::vector<Property> props;
};

/// Reads values from the body, ASCII or binary, never past its end.
class Body {
 public:
  Body(std::string_view data, bool binary, const std::string& name) : d_(data), binary_(binary), name_(name) {}

  double read(Type t, const char* what) {
    if (binary_) {
      const std::size_t n = type_size(t);
      if (pos_ + n > d_.size()) throw DataError(name_, std::string("truncated binary data while reading ") + what);
      unsigned char b[8];
      std::memcpy(b, d_.data() + pos_, n);  // little-endian files on a little-endian host (checked at start)
      pos_ += n;
      switch (t) {
        case Type::i8: { std::int8_t v; std::memcpy(&v, b, 1); return v; }
        case Type::u8: return b[0];
        case Type::i16: { std::int16_t v; std::memcpy(&v, b, 2); return v; }
        case Type::u16: { std::uint16_t v; std::memcpy(&v, b, 2); return v; }
        case Type::i32: { std::int32_t v; std::memcpy(&v, b, 4); return v; }
        case Type::u32: { std::uint32_t v; std::memcpy(&v, b, 4); return v; }
        case Type::f32: { float v; std::memcpy(&v, b, 4); return v; }
        case Type::f64: { double v; std::memcpy(&v, b, 8); return v; }
      }
      return 0;
    }
    while (pos_ < d_.size() && std::isspace(static_cast<unsigned char>(d_[pos_]))) ++pos_;
    const std::size_t begin = pos_;
    while (pos_ < d_.size() && !std::isspace(static_cast<unsigned char>(d_[pos_]))) ++pos_;
    if (begin == pos_) throw DataError(name_, std::string("unexpected end of data while reading ") + what);
    const std::string token(d_.substr(begin, pos_ - begin));
    char* end = nullptr;
    const double v = std::strtod(token.c_str(), &end);
    if (end == nullptr || *end != '\0') throw DataError(name_, "expected a number for " + std::string(what) + ", got '" + token.substr(0, 30) + "'");
    return v;
  }

 private:
  std::string_view d_;
  bool binary_;
  const std::string& name_;
  std::size_t pos_ = 0;
};

}  // namespace

Mesh parse_ply(std::string_view bytes, const std::string& name) {
  const std::size_t header_end = bytes.find("end_header");
  if (bytes.substr(0, 3) != "ply") throw DataError(name, "not a PLY file (no 'ply' magic)");
  if (header_end == std::string_view::npos) throw DataError(name, "PLY header has no end_header");
  std::size_t body_start = bytes.find('\n', header_end);
  if (body_start == std::string_view::npos) throw DataError(name, "PLY header has no end_header line");
  ++body_start;
  const std::string header(bytes.substr(0, header_end));
  std::vector<Element> elements;
  bool binary = false, have_format = false;
  std::size_t line_no = 0;
  std::size_t start = 0;
  while (start < header.size()) {
    std::size_t end = header.find('\n', start);
    if (end == std::string::npos) end = header.size();
    std::string line = header.substr(start, end - start);
    start = end + 1;
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::vector<std::string> w;
    for (std::size_t i = 0; i < line.size();) {
      while (i < line.size() && line[i] == ' ') ++i;
      const std::size_t b = i;
      while (i < line.size() && line[i] != ' ') ++i;
      if (i > b) w.push_back(line.substr(b, i - b));
    }
    if (w.empty() || w[0] == "ply" || w[0] == "comment" || w[0] == "obj_info") continue;
    const std::string where = "header line " + std::to_string(line_no) + ": ";
    if (w[0] == "format") {
      if (w.size() < 2) throw DataError(name, where + "format without a value");
      if (w[1] == "ascii") binary = false;
      else if (w[1] == "binary_little_endian") binary = true;
      else if (w[1] == "binary_big_endian") throw DataError(name, where + "binary_big_endian PLY is not supported");
      else throw DataError(name, where + "unknown format '" + w[1] + "'");
      have_format = true;
    } else if (w[0] == "element") {
      if (w.size() != 3) throw DataError(name, where + "expected 'element NAME COUNT'");
      Element e;
      e.name = w[1];
      const auto [p, ec] = std::from_chars(w[2].data(), w[2].data() + w[2].size(), e.count);
      if (ec != std::errc() || p != w[2].data() + w[2].size()) throw DataError(name, where + "bad element count '" + w[2] + "'");
      // Each element needs at least one byte of body: a corrupt count cannot make us allocate much.
      if (e.count > bytes.size()) throw DataError(name, where + "element count " + w[2] + " exceeds the file size");
      elements.push_back(e);
    } else if (w[0] == "property") {
      if (elements.empty()) throw DataError(name, where + "property before any element");
      Property pr;
      if (w.size() == 5 && w[1] == "list") {
        pr.is_list = true;
        if (!parse_type(w[2], pr.count_type) || !parse_type(w[3], pr.type))
          throw DataError(name, where + "unknown list property types");
        pr.name = w[4];
      } else if (w.size() == 3) {
        if (!parse_type(w[1], pr.type)) throw DataError(name, where + "unknown property type '" + w[1] + "'");
        pr.name = w[2];
      } else {
        throw DataError(name, where + "malformed property line");
      }
      elements.back().props.push_back(pr);
    } else {
      throw DataError(name, where + "unexpected keyword '" + w[0] + "'");
    }
  }
  if (!have_format) throw DataError(name, "PLY header has no format line");

  Mesh mesh;
  Body body(bytes.substr(body_start), binary, name);
  bool have_vertices = false;
  for (const Element& e : elements) {
    if (e.name == "vertex") {
      have_vertices = true;
      int ix = -1, iy = -1, iz = -1, inx = -1, iny = -1, inz = -1, ir = -1, ig = -1, ib = -1;
      for (std::size_t k = 0; k < e.props.size(); ++k) {
        const std::string& n = e.props[k].name;
        const int kk = static_cast<int>(k);
        if (n == "x") ix = kk; else if (n == "y") iy = kk; else if (n == "z") iz = kk;
        else if (n == "nx") inx = kk; else if (n == "ny") iny = kk; else if (n == "nz") inz = kk;
        else if (n == "red") ir = kk; else if (n == "green") ig = kk; else if (n == "blue") ib = kk;
        if (e.props[k].is_list) throw DataError(name, "vertex property '" + n + "' is a list");
      }
      if (ix < 0 || iy < 0 || iz < 0) throw DataError(name, "vertex element lacks x, y or z");
      const bool normals = inx >= 0 && iny >= 0 && inz >= 0, colors = ir >= 0 && ig >= 0 && ib >= 0;
      mesh.vertices.resize(e.count);
      if (normals) mesh.normals.resize(e.count);
      if (colors) mesh.colors.resize(e.count);
      std::vector<double> v(e.props.size());
      for (std::size_t i = 0; i < e.count; ++i) {
        for (std::size_t k = 0; k < e.props.size(); ++k) v[k] = body.read(e.props[k].type, "a vertex property");
        mesh.vertices[i] = Eigen::Vector3f(float(v[ix]), float(v[iy]), float(v[iz]));
        if (!mesh.vertices[i].allFinite()) throw DataError(name, "vertex " + std::to_string(i) + " is not finite");
        if (normals) mesh.normals[i] = Eigen::Vector3f(float(v[inx]), float(v[iny]), float(v[inz]));
        if (colors)
          mesh.colors[i] = {static_cast<std::uint8_t>(std::clamp(v[ir], 0.0, 255.0)),
                            static_cast<std::uint8_t>(std::clamp(v[ig], 0.0, 255.0)),
                            static_cast<std::uint8_t>(std::clamp(v[ib], 0.0, 255.0))};
      }
    } else if (e.name == "face") {
      if (!have_vertices) throw DataError(name, "face element before the vertex element");
      for (std::size_t i = 0; i < e.count; ++i) {
        for (const Property& pr : e.props) {
          if (!pr.is_list) {
            body.read(pr.type, "a face property");
            continue;
          }
          const double cnt = body.read(pr.count_type, "a face's vertex count");
          if (!(cnt >= 0) || cnt > 1000 || cnt != std::floor(cnt))
            throw DataError(name, "face " + std::to_string(i) + " has a bad vertex count");
          std::vector<std::uint32_t> idx(static_cast<std::size_t>(cnt));
          for (auto& k : idx) {
            const double x = body.read(pr.type, "a face index");
            if (!(x >= 0) || x >= static_cast<double>(mesh.vertices.size()) || x != std::floor(x))
              throw DataError(name, "face " + std::to_string(i) + " refers to vertex " + std::to_string(x) +
                                        " of " + std::to_string(mesh.vertices.size()));
            k = static_cast<std::uint32_t>(x);
          }
          if (pr.name == "vertex_indices" || pr.name == "vertex_index")
            for (std::size_t k = 2; k < idx.size(); ++k) mesh.faces.push_back({idx[0], idx[k - 1], idx[k]});
        }
      }
    } else {
      for (std::size_t i = 0; i < e.count; ++i)
        for (const Property& pr : e.props) {
          if (!pr.is_list) {
            body.read(pr.type, ("element " + e.name).c_str());
          } else {
            const double cnt = body.read(pr.count_type, ("element " + e.name).c_str());
            if (!(cnt >= 0) || cnt > 1e6) throw DataError(name, "element " + e.name + " has a bad list count");
            for (int k = 0; k < static_cast<int>(cnt); ++k) body.read(pr.type, ("element " + e.name).c_str());
          }
        }
    }
  }
  if (!have_vertices) throw DataError(name, "PLY file has no vertex element");
  return mesh;
}

Mesh read_ply(const std::string& path) { return parse_ply(detail::read_file_bytes(path), path); }

}  // namespace pose
