#include "colmap_ext/util/logging.h"

#include <unistd.h>

#include <cstdio>

namespace deepaat {

void InitLogging(const char* argv0) {
  FLAGS_logtostderr = true;
  FLAGS_colorlogtostderr = isatty(fileno(stderr)) == 1;
  if (!google::IsGoogleLoggingInitialized()) google::InitGoogleLogging(argv0);
}

}  // namespace deepaat
