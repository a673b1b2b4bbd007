// `deepaat mapper --database_path DB --image_path IMAGES --output_path OUT`:
// the drop-in replacement for `colmap mapper` (flags in COLMAP style, our
// own under --DeepAAT.*; mapper_flags.h). `deepaat predict` runs it too.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <iostream>
#include <string>

#include "mapper/cli/commands.h"
#include "mapper/cli/mapper_flags.h"

namespace deepaat {

int RunMapperCommand(int argc, char** argv, MapperMode mode) {
  const bool predict = mode == MapperMode::kPredict;
  CLI::App app(predict ? "The network's raw result as a COLMAP model: predicted poses, tracks "
                         "triangulated from the predicted inliers, no bundle adjustment"
                       : "Aerial triangulation of a COLMAP database (replaces `colmap mapper`)",
               predict ? "predict" : "mapper");
  MapperFlags flags(mode);
  AddMapperFlags(&app, &flags);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& error) {
    return app.exit(error);
  }
  const MapperOptions options = ResolveMapperFlags(flags);
  if (predict && options.pose_init.type != PoseInitType::kNetwork) {
    std::printf("note: predict with --DeepAAT.pose_init %s writes the baseline's poses\n",
                flags.pose_init.c_str());
    std::fflush(stdout);  // before the log of the run, where it belongs
  }
  const MapperReport report = RunMapperPipeline(options, ResolveWriterFlags(flags), flags.paths);
  std::cout << FormatMapperReport(report) << std::flush;
  return 0;
}

int RunMapper(int argc, char** argv) { return RunMapperCommand(argc, argv, MapperMode::kMapper); }

}  // namespace deepaat
