// main() of every gtest executable (tests/CMakeLists.txt's deepaat_add_test).
// The library logs its progress through glog (colmap_ext/util/logging.h);
// tests show only warnings and errors, so that a failure is not buried in
// progress lines. DEEPAAT_TEST_VERBOSE=1 in the environment shows everything
// (e.g. `DEEPAAT_TEST_VERBOSE=1 build/tests/pipeline/pipeline_mapper_test`).
// A test that checks what is logged captures it with test::LogCapture
// (tests/test_util.h), at INFO whatever the level set here.
#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>

#include "colmap_ext/util/logging.h"

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  deepaat::InitLogging(argv[0]);
  const char* verbose = std::getenv("DEEPAAT_TEST_VERBOSE");
  if (verbose == nullptr || std::strcmp(verbose, "1") != 0) FLAGS_minloglevel = google::WARNING;
  return RUN_ALL_TESTS();
}
