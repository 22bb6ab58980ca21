#pragma once
// Helpers shared by the pose application's tests (internal to the tests).

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <system_error>

#include <unistd.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "pose/error.hpp"
#include "pose/geometry.hpp"

namespace pose::test {

/// The shared LINEMOD-Occlusion dataset (BOP layout), read by the tests, never written.
inline const std::string kLmo = std::string(GMOPT_SHARED_DATA_DIR) + "/pose/lmo";

/// The shared real background frames (pose/backgrounds.hpp), read by the tests, never written.
inline const std::string kBackgrounds = std::string(GMOPT_SHARED_DATA_DIR) + "/backgrounds";
/// The shared YCB-Video frames (a BOP dataset without models_eval/), read by the tests, never written.
inline const std::string kYcbv = std::string(GMOPT_SHARED_DATA_DIR) + "/pose/ycbv-val";

/// The camera with its resolution, focal lengths and principal point scaled by `factor`: the same view at another
/// resolution (0.5: half; 2: twice, each pixel's centre where it was).
inline pose::Camera scaled_camera(pose::Camera c, double factor) {
  c.fx *= factor;
  c.fy *= factor;
  c.cx *= factor;
  c.cy *= factor;
  c.width = static_cast<int>(c.width * factor);
  c.height = static_cast<int>(c.height * factor);
  return c;
}

/// A folder for one test process (ctest runs the tests of a file as parallel processes), removed at exit.
class ProcessDir {
 public:
  explicit ProcessDir(const std::string& prefix)
      : path_(std::filesystem::temp_directory_path() / (prefix + std::to_string(getpid()))) {
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~ProcessDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  ProcessDir(const ProcessDir&) = delete;
  ProcessDir& operator=(const ProcessDir&) = delete;
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

/// This test process's own folder (ctest runs the tests of a file as parallel processes, so the pid tells them
/// apart), made on first use and removed at exit.
inline const std::filesystem::path& process_dir() {
  static const ProcessDir d("pose_app_test_");
  return d.path();
}

/// A small folder of real background frames: `count` frames of the shared ones, one from each of as many sources,
/// copied with their frames.json entries (loading all of them would cost the tests seconds under the sanitizers).
inline std::string tiny_backgrounds(const std::filesystem::path& dir, std::size_t count = 3) {
  namespace fs = std::filesystem;
  fs::create_directories(dir);
  std::ifstream in(kBackgrounds + "/frames.json");
  const nlohmann::json all = nlohmann::json::parse(in);
  nlohmann::json kept = nlohmann::json::array();
  std::set<std::string> sources;
  for (const auto& e : all) {
    const std::string rgb = e["rgb"].get<std::string>(), depth = e["depth"].get<std::string>();
    const std::string source = rgb.substr(0, rgb.find('/'));
    if (sources.count(source) || kept.size() >= count) continue;
    sources.insert(source);
    for (const std::string& f : {rgb, depth}) {
      fs::create_directories((dir / f).parent_path());
      fs::copy_file(kBackgrounds + "/" + f, dir / f, fs::copy_options::overwrite_existing);
    }
    kept.push_back(e);
  }
  std::ofstream(dir / "frames.json") << kept.dump(1);
  return dir.string();
}

/// Runs a shell command; returns its output (stdout and stderr) and stores the exit status.
inline std::string run(const std::string& cmd, int* status = nullptr) {
  FILE* pipe = popen((cmd + " 2>&1").c_str(), "r");
  std::string out;
  char buf[4096];
  while (pipe && std::fgets(buf, sizeof buf, pipe)) out += buf;
  const int rc = pipe ? pclose(pipe) : -1;
  if (status) *status = rc;
  return out;
}

/// Expects read() to throw DataError with a message that contains `name` (the file) and `phrase` (what is wrong);
/// a reader that accepts the input fails the test.
template <class Read>
void expect_rejected(Read&& read, const std::string& name, const std::string& phrase) {
  try {
    read();
    ADD_FAILURE() << name << " accepted (expected: " << phrase << ")";
  } catch (const DataError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(name), std::string::npos) << msg;
    EXPECT_NE(msg.find(phrase), std::string::npos) << name << ": " << msg;
  }
}

}  // namespace pose::test
