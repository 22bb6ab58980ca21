#pragma once
// Errors of the pose application. Every reader throws DataError with a message that names the file and the problem.

#include <stdexcept>
#include <string>

namespace pose {

class DataError : public std::runtime_error {
 public:
  DataError(const std::string& file, const std::string& message) : std::runtime_error(file + ": " + message) {}
};

}  // namespace pose
