#pragma once
// Shared test helpers: temporary folders, the shared data sets, running
// commands (the real `colmap`, our `deepaat`).
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/file.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <sstream>
#include <string>

#include "colmap_ext/util/logging.h"

namespace deepaat::test {

// What the library logs from construction to Stop(), at INFO whatever
// the test binary's level (tests/test_main.cc). The log goes to stderr.
class LogCapture {
 public:
  LogCapture() : min_level_(FLAGS_minloglevel) {
    FLAGS_minloglevel = google::GLOG_INFO;
    testing::internal::CaptureStderr();
  }
  ~LogCapture() {
    if (!stopped_) Stop();
  }
  std::string Stop() {
    stopped_ = true;
    FLAGS_minloglevel = min_level_;
    return testing::internal::GetCapturedStderr();
  }

 private:
  int min_level_;
  bool stopped_ = false;
};

// A fresh folder under the system temp dir, removed when the object dies.
class TempDir {
 public:
  TempDir() {
    std::random_device rd;
    path_ = std::filesystem::temp_directory_path() /
            ("deepaat_test_" + std::to_string(rd()) + "_" + std::to_string(rd()));
    std::filesystem::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  const std::filesystem::path& path() const { return path_; }
  std::string operator/(const std::string& name) const { return (path_ / name).string(); }

 private:
  std::filesystem::path path_;
};

// A folder that `make(folder)` fills once per build of the deepaat binary,
// shared by the test processes (gtest_discover_tests runs every test in a
// process of its own, and ctest -j runs them side by side): made under a
// lock into a staging folder, renamed into place, kept in the build tree.
inline std::string CachedFolder(const std::string& name,
                                const std::function<void(const std::string&)>& make) {
  namespace fs = std::filesystem;
  const fs::path root = fs::path(DEEPAAT_TEST_CACHE_DIR);
  fs::create_directories(root);
  const auto stamp = fs::last_write_time(DEEPAAT_BINARY).time_since_epoch().count();
  const fs::path folder = root / (name + "_" + std::to_string(stamp));
  const int lock = ::open((root / (name + ".lock")).c_str(), O_CREAT | O_RDWR, 0644);
  if (lock >= 0) ::flock(lock, LOCK_EX);
  if (!fs::exists(folder)) {
    const fs::path staging = root / (name + ".partial");
    fs::remove_all(staging);
    fs::create_directories(staging);
    make(staging.string());
    for (const fs::directory_entry& old : fs::directory_iterator(root)) {  // earlier builds'
      if (old.path().filename().string().rfind(name + "_", 0) == 0) fs::remove_all(old.path());
    }
    fs::rename(staging, folder);
  }
  if (lock >= 0) ::close(lock);  // releases the lock
  return folder.string();
}

inline std::string SharedDataDir() { return DEEPAAT_SHARED_DATA_DIR; }
inline std::string TestDataDir() { return DEEPAAT_TEST_DATA_DIR; }
inline std::string DeepaatBinary() { return DEEPAAT_BINARY; }
inline std::string SourceDir() { return DEEPAAT_SOURCE_DIR; }

// Path of a shared data set (e.g. "odm_test_data"), or "" if it is absent.
inline std::string SharedDataSet(const std::string& name) {
  const std::filesystem::path dir = std::filesystem::path(SharedDataDir()) / name;
  return std::filesystem::exists(dir / "database.db") ? dir.string() : std::string();
}

#define DEEPAAT_REQUIRE_SHARED_DATA_SET(var, name)                                      \
  const std::string var = ::deepaat::test::SharedDataSet(name);                         \
  if (var.empty()) {                                                                    \
    GTEST_SKIP() << "shared data set '" << name << "' not found under "                 \
                 << ::deepaat::test::SharedDataDir() << " (only in the dev workplace)"; \
  }

struct CommandResult {
  int exit_code = -1;
  std::string output;  // stdout and stderr together
};

// Runs a shell command, capturing its combined output.
inline CommandResult RunCommand(const std::string& command) {
  CommandResult result;
  const std::string full = command + " 2>&1";
  FILE* pipe = popen(full.c_str(), "r");
  if (pipe == nullptr) return result;
  char buffer[4096];
  while (fgets(buffer, sizeof(buffer), pipe) != nullptr) result.output += buffer;
  const int status = pclose(pipe);
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return result;
}

inline std::string ReadFileBytes(const std::string& path) {
  std::ifstream file(path, std::ios::binary);
  std::ostringstream stream;
  stream << file.rdbuf();
  return stream.str();
}

}  // namespace deepaat::test
