#pragma once
// Flags shared by `deepaat mapper` and `deepaat predict` (same flags, as
// the network issue asks), parsed with CLI11 in COLMAP style: COLMAP's own
// under --Mapper.*, ours under --DeepAAT.*. A library apart from the
// command so that tests parse them in-process.
#include <CLI/CLI.hpp>

#include <string>

#include "mapper/cli/mapper_run.h"

namespace deepaat {

// What the flags set before names are resolved into MapperOptions.
struct MapperFlags {
  explicit MapperFlags(MapperMode mode);
  MapperOptions options;
  MapperPaths paths;
  std::string image_list_path;
  std::string output_type = "BIN";
  std::string output_frame = "ENU";
  std::string pose_init = "network";
  std::string loss_function = "cauchy";
  std::string trust_region = "dogleg";
  double gps_prior_sigma_m;
  int refine_focal = 1, refine_principal = 0, refine_extra = 1;
  int use_gps_prior = 1, readmit_outliers = 1, restart_classically = 1, write_rigs_frames = 0;
  int calibrate_distortion = 1;
};

// Declares every flag on `app`, bound to `flags` (which must outlive it).
void AddMapperFlags(CLI::App* app, MapperFlags* flags);

// The options the parsed flags ask for: names resolved, the image list
// read, shared settings propagated to the stages. Throws deepaat::Error on
// a bad name or list.
MapperOptions ResolveMapperFlags(const MapperFlags& flags);

// The model writer's options the flags ask for; deepaat::Error on a bad name.
ModelWriterOptions ResolveWriterFlags(const MapperFlags& flags);

// Parses the flags, runs the pipeline in `mode`, prints the report.
int RunMapperCommand(int argc, char** argv, MapperMode mode);

}  // namespace deepaat
