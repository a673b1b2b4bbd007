#pragma once
// Logging as in COLMAP and GLOMAP: glog's LOG(INFO) for progress,
// LOG(WARNING) for what the user should know, LOG(ERROR) for failures that
// do not throw (those that do are an Error, printed once by the caller).
// Library code logs only through these; the results a command prints for
// users and scripts go to stdout from mapper/cli.
#include <glog/logging.h>

namespace deepaat {

// Once, first thing in an executable's main: logs to stderr as `colmap`
// does, in colour only when stderr is a terminal.
void InitLogging(const char* argv0);

}  // namespace deepaat
