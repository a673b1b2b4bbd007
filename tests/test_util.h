#pragma once
// Shared test helpers: temporary folders, the shared data sets, running
// commands (the real `colmap`, our `deepaat`).
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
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

inline std::string SharedDataDir() { return DEEPAAT_SHARED_DATA_DIR; }
inline std::string TestDataDir() { return DEEPAAT_TEST_DATA_DIR; }
inline std::string DeepaatBinary() { return DEEPAAT_BINARY; }
inline std::string SourceDir() { return DEEPAAT_SOURCE_DIR; }

// Path of a shared data set (e.g. "odm_test_data"), or "" if it is absent.
inline std::string SharedDataSet(const std::string& name) {
  const std::filesystem::path dir = std::filesystem::path(SharedDataDir()) / name;
  return std::filesystem::exists(dir / "database.db") ? dir.string() : std::string();
}

#define DEEPAAT_REQUIRE_SHARED_DATA_SET(var, name)                                   \
  const std::string var = ::deepaat::test::SharedDataSet(name);                      \
  if (var.empty()) {                                                                 \
    GTEST_SKIP() << "shared data set '" << name << "' not found under "              \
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
