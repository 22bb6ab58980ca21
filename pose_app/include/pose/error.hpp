#pragma once
// Errors of the pose application. Every reader throws DataError with a message that names the file and the problem.

#include <stdexcept>
#include <string>
#include <utility>

namespace pose {

class DataError : public std::runtime_error {
 public:
  DataError(const std::string& file, const std::string& message) : std::runtime_error(file + ": " + message) {}
};

namespace detail {
inline std::string key_text(int key) { return std::to_string(key); }
inline std::string key_text(const std::pair<int, int>& key) {
  return "(" + std::to_string(key.first) + ", " + std::to_string(key.second) + ")";
}
}  // namespace detail

/// m.at(key) for lookups that hold by construction: if one ever fails, the message says what was missing
/// ("object 5 of the loaded models"), never a bare "map::at".
template <class Map, class Key>
const typename Map::mapped_type& lookup(const Map& m, const Key& key, const char* what) {
  const auto it = m.find(key);
  if (it == m.end()) throw std::out_of_range(std::string("internal error: ") + what + " " + detail::key_text(key) + " is missing");
  return it->second;
}

}  // namespace pose
