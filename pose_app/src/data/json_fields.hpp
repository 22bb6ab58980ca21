#pragma once
// Typed access to JSON files for the readers (internal): every missing key, wrong type or out-of-range value
// throws DataError naming the file, where in it (`where`, e.g. "image 3: ") and what is wrong.

#include <nlohmann/json.hpp>

#include <array>
#include <cmath>
#include <string>

#include "data/file_bytes.hpp"
#include "pose/error.hpp"

namespace pose::detail {

inline nlohmann::json read_json(const std::string& path) {
  const std::string text = read_file_bytes(path);
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {  // syntax errors, and numbers beyond a double (out_of_range)
    throw DataError(path, std::string("invalid JSON: ") + e.what());
  }
}

inline const nlohmann::json& member(const nlohmann::json& j, const char* key, const std::string& path,
                                    const std::string& where) {
  if (!j.is_object() || !j.contains(key)) throw DataError(path, where + "missing \"" + key + "\"");
  return j.at(key);
}

inline double number(const nlohmann::json& j, const char* key, const std::string& path, const std::string& where) {
  const nlohmann::json& v = member(j, key, path, where);
  if (!v.is_number()) throw DataError(path, where + "\"" + key + "\" is not a number");
  return v.get<double>();
}

/// `v` as an int if it is a whole number in int's range (a double cast to int out of range is undefined behaviour).
inline int whole(double v, const std::string& path, const std::string& what) {
  if (!(std::abs(v) < 2147483647.0) || v != std::floor(v))
    throw DataError(path, what + " is not an integer in the range of int");
  return static_cast<int>(v);
}

inline int integer(const nlohmann::json& j, const char* key, const std::string& path, const std::string& where) {
  return whole(number(j, key, path, where), path, where + "\"" + key + "\"");
}

/// `v` as an array of exactly N numbers; `what` names it in the messages. (Numbers are finite: read_json rejects
/// those beyond a double.)
template <std::size_t N>
std::array<double, N> array_numbers(const nlohmann::json& v, const std::string& path, const std::string& what) {
  if (!v.is_array() || v.size() != N) throw DataError(path, what + " must be " + std::to_string(N) + " numbers (an array)");
  std::array<double, N> out{};
  for (std::size_t i = 0; i < N; ++i) {
    if (!v[i].is_number()) throw DataError(path, what + "[" + std::to_string(i) + "] is not a number");
    out[i] = v[i].get<double>();
  }
  return out;
}

template <std::size_t N>
std::array<double, N> numbers(const nlohmann::json& j, const char* key, const std::string& path,
                              const std::string& where) {
  return array_numbers<N>(member(j, key, path, where), path, where + "\"" + key + "\"");
}

inline std::string text(const nlohmann::json& j, const char* key, const std::string& path, const std::string& where) {
  const nlohmann::json& v = member(j, key, path, where);
  if (!v.is_string()) throw DataError(path, where + "\"" + key + "\" is not a string");
  return v.get<std::string>();
}

}  // namespace pose::detail
