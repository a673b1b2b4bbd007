#pragma once
// Flags shared by `deepaat mapper` and `deepaat predict` (same flags, as
// the network issue asks), parsed with CLI11 in COLMAP style.
#include "mapper/cli/mapper_run.h"

namespace deepaat {

// Parses the flags, runs the pipeline in `mode`, prints the report.
int RunMapperCommand(int argc, char** argv, MapperMode mode);

}  // namespace deepaat
