#pragma once
// Flags shared by `deepaat mapper` and `deepaat predict` (same flags, as
// the network issue asks), parsed with CLI11 in COLMAP style: COLMAP's own
// under --Mapper.*, ours under --DeepAAT.<field> (option_flags.h). A library
// apart from the command so that tests parse them in-process.
#include <CLI/CLI.hpp>
#include <string>
#include <vector>

#include "mapper/cli/mapper_run.h"
#include "mapper/cli/option_flags.h"

namespace deepaat {

// What the flags set, bound in place.
struct MapperFlags {
  explicit MapperFlags(MapperMode mode);
  MapperOptions options;
  ModelWriterOptions writer;
  MapperPaths paths;
  std::string image_list_path;
};

// Declares every flag on `app`, bound to `flags` (which, like the returned
// registry, must outlive it).
OptionFlags AddMapperFlags(CLI::App* app, MapperFlags* flags);

// Checks every bound option (deepaat::Error naming the flag of the first
// bad one); reads no file.
void CheckMapperFlags(const OptionFlags& registry, const MapperFlags& flags);

// The options the parsed flags ask for: the image list read. Throws
// deepaat::Error on a bad list.
MapperOptions ResolveMapperFlags(const MapperFlags& flags);

// `app.parse`, with every error but -h turned into a one-line
// deepaat::Error naming the flag; false: -h was answered, exit with `*code`.
bool ParseFlags(CLI::App* app, const std::vector<std::string>& args, int* code);

// Parses the flags, checks them, runs the pipeline in `mode`, prints the
// report. Throws deepaat::Error on a bad flag before any file is read.
int RunMapperCommand(const std::vector<std::string>& args, MapperMode mode);
int RunMapperCommand(int argc, char** argv, MapperMode mode);

}  // namespace deepaat
