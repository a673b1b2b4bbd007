// deepaat: COLMAP-style command dispatcher (`deepaat <command> [--options]`).
#include <cstring>
#include <exception>
#include <iostream>
#include <string>
#include <vector>

#include "colmap_ext/util/error.h"
#include "colmap_ext/util/logging.h"
#include "mapper/cli/commands.h"

namespace {

struct Command {
  const char* name;
  int (*run)(int argc, char** argv);
  const char* summary;
};

const std::vector<Command>& Commands() {
  static const std::vector<Command> commands = {
      {"database_info", deepaat::RunDatabaseInfo,
       "Summarise a COLMAP database (images, cameras, GPS, matches)"},
      {"mapper", deepaat::RunMapper,
       "Aerial triangulation of a database into OUT/0, OUT/1... (replaces colmap mapper)"},
      {"predict", deepaat::RunPredict,
       "The network's raw poses + triangulated inliers as a model (no BA)"},
      {"simulate", deepaat::RunSimulate,
       "Synthetic UAV survey: COLMAP database + ground truth (docs/simulator.md)"},
      {"label", deepaat::RunLabel, "Inlier labels for a COLMAP database of rendered survey photos"},
      {"evaluate", deepaat::RunEvaluate,
       "Compare a model with a reference (errors, points, inlier Acc/Pre/Rec/F1)"},
      {"bundle_adjuster", deepaat::RunBundleAdjuster,
       "Bundle-adjust a COLMAP model (as colmap bundle_adjuster)"},
      {"train", deepaat::RunTrain,
       "Train the DeepAAT network on simulated/real blocks (docs/network.md)"},
      {"convert_weights", deepaat::RunConvertWeights,
       "Convert a version-2 weights file (.pt) to version 3 (docs/formats.md)"},
  };
  return commands;
}

void PrintHelp() {
  std::cout << "DeepAAT -- learned aerial triangulation for COLMAP databases\n\n"
               "Usage:\n  deepaat <command> [options]\n  deepaat <command> -h\n\n"
               "Commands:\n  help\n";
  for (const Command& command : Commands()) {
    std::cout << "  " << command.name;
    for (size_t i = std::strlen(command.name); i < 18; ++i) std::cout << ' ';
    std::cout << command.summary << "\n";
  }
}

}  // namespace

int main(int argc, char** argv) {
  deepaat::InitLogging(argv[0]);
  if (argc < 2 || std::strcmp(argv[1], "help") == 0 || std::strcmp(argv[1], "-h") == 0 ||
      std::strcmp(argv[1], "--help") == 0) {
    PrintHelp();
    return 0;
  }
  for (const Command& command : Commands()) {
    if (std::strcmp(argv[1], command.name) != 0) continue;
    try {
      return command.run(argc - 1, argv + 1);
    } catch (const deepaat::Error& error) {
      std::cerr << "error: " << error.what() << std::endl;
      return 1;
    } catch (const std::exception& error) {
      std::cerr << "error: unexpected failure: " << error.what() << std::endl;
      return 1;
    }
  }
  std::cerr << "error: unknown command '" << argv[1] << "' (see `deepaat help`)" << std::endl;
  return 1;
}
