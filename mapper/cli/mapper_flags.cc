#include "mapper/cli/mapper_flags.h"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>

#include "colmap_ext/util/error.h"
#include "network/pose_network.h"

namespace deepaat {
namespace {

std::vector<std::string> ReadImageList(const std::string& path) {
  std::ifstream file(path);
  if (!file) throw Error("cannot read image list " + path);
  std::vector<std::string> names;
  std::string line;
  while (std::getline(file, line)) {
    while (!line.empty() && (line.back() == '\r' || line.back() == ' ')) line.pop_back();
    if (!line.empty()) names.push_back(line);
  }
  if (names.empty()) throw Error("image list " + path + " names no image");
  return names;
}

std::string ModelFormatName(ModelFormat format) {
  return format == ModelFormat::kText ? "TXT" : "BIN";
}

std::string OutputFrameName(OutputFrame frame) {
  return frame == OutputFrame::kEcef ? "ECEF" : "ENU";
}

// A file to be written: its folder must exist.
const CLI::Validator kFolderExists(
    [](std::string& path) {
      const std::filesystem::path parent = std::filesystem::path(path).parent_path();
      if (parent.empty() || std::filesystem::is_directory(parent)) return std::string();
      return "folder " + parent.string() + " does not exist";
    },
    "PATH");

// The output folder: COLMAP's mapper writes into an existing one too.
const CLI::Validator kOutputFolderExists(
    [](std::string& path) {
      if (std::filesystem::is_directory(path)) return std::string();
      return path + " does not exist (create it first, as for COLMAP)";
    },
    "DIR");

void AddInputOutputFlags(OptionFlags* flags, MapperFlags* f) {
  CLI::App* app = flags->app();
  app->add_option("--database_path", f->paths.database_path, "COLMAP database (read only)")
      ->required();
  flags->Add("--image_path", &f->paths.image_path, "Image folder (for point colours)")
      ->check(CLI::ExistingDirectory);
  flags
      ->Add("--output_path", &f->paths.output_path, "Existing folder; models go to OUT/0, OUT/1...")
      ->required()
      ->check(kOutputFolderExists);
  flags->Add("--image_list_path", &f->image_list_path, "Only reconstruct the images named here")
      ->check(CLI::ExistingFile);
  flags
      ->Add("--report_path", &f->paths.report_path,
            "Write the run report (JSON: timings, per-image outcome and reason, per-cluster "
            "guard and network figures, the options; docs/formats.md) to this file")
      ->check(kFolderExists);
  ModelWriterOptions& writer = f->writer;
  flags->AddNamed<ModelFormat>("--output_type", &writer.format, ParseModelFormat, ModelFormatName,
                               "BIN or TXT");
  flags->AddNamed<OutputFrame>("--DeepAAT.output_frame", &writer.frame, OutputFrameFromName,
                               OutputFrameName, "ENU (local metres) or ECEF");
  flags->Add("--DeepAAT.write_rigs_and_frames", &writer.write_rigs_and_frames,
             "Also write COLMAP 4's rigs.bin and frames.bin (BIN only; 0: COLMAP 3.8's three "
             "files, which COLMAP 4 reads too)");
  flags->AddDeprecated("--DeepAAT.write_rigs_frames", "--DeepAAT.write_rigs_and_frames",
                       &writer.write_rigs_and_frames);
}

void AddSceneLoaderFlags(OptionFlags* flags, SceneLoaderOptions* scene) {
  flags->Add("--Mapper.min_num_matches", &scene->min_num_matches,
             "Minimum inlier matches of a verified pair");
}

void AddClusteringFlags(OptionFlags* flags, ClusteringOptions* clustering) {
  flags->Add("--DeepAAT.max_cluster_size", &clustering->max_cluster_size,
             "Images per network cluster (normalized-cut bisection)");
}

void AddPoseInitFlags(OptionFlags* flags, PoseInitOptions* o) {
  flags->AddNamed<PoseInitType>(
      "--DeepAAT.pose_init", &o->type, PoseInitTypeFromName, PoseInitTypeName,
      "network (the DeepAAT network), gps (GPS-only baseline: nadir, flight yaw) or "
      "gps_rotavg (GPS centres, rotations averaged from the pairs)");
  flags
      ->Add("--DeepAAT.weights_path", &o->weights_path,
            "Network weights (default: " + DefaultWeightsPath() + ")")
      ->check(CLI::ExistingFile);
  flags->Add("--DeepAAT.inlier_threshold", &o->inlier_threshold,
             "Observation kept iff its inlier score > this");
  flags->Add("--DeepAAT.skip_rotation_guard", &o->skip_rotation_guard,
             "1: trust the network's rotations (no check against the averaged pair rotations)");
  flags->Add("--DeepAAT.max_rotation_disagreement_deg", &o->max_rotation_disagreement_deg,
             "Network rotations further (deg) from the averaged pair rotations are replaced");
  flags->AddDeprecated("--DeepAAT.max_rotation_disagreement",
                       "--DeepAAT.max_rotation_disagreement_deg",
                       &o->max_rotation_disagreement_deg);
  flags->Add("--DeepAAT.max_replaced_rotation_fraction", &o->max_replaced_rotation_fraction,
             "A cluster with more than this fraction of its network rotations contradicted "
             "starts from gps_rotavg's initialisation instead (>= 1: never)");
}

void AddInitialReconstructionFlags(OptionFlags* flags, InitialReconstructionOptions* o) {
  flags->Add("--DeepAAT.skip_coarse_adjustment", &o->skip_coarse_adjustment,
             "1: no coarse BA rounds; the global BA starts from the initial triangulation");
  flags->Add("--DeepAAT.max_coarse_rounds", &o->max_coarse_rounds,
             "Coarse BA rounds from the initial poses (>= 1)");
  flags->Add("--DeepAAT.coarse_hold_intrinsics_above_px", &o->hold_intrinsics_above_px,
             "px; a coarse round starting from a larger median error holds focal length and "
             "distortion (0: never)");
  flags->AddDeprecated("--DeepAAT.coarse_hold_intrinsics_above",
                       "--DeepAAT.coarse_hold_intrinsics_above_px", &o->hold_intrinsics_above_px);
}

void AddGlobalRefinementFlags(OptionFlags* flags, GlobalRefinementOptions* o) {
  AddBundleAdjustmentFlags(flags, BundleAdjustmentFlagStyle::kMapper, &o->bundle_adjustment);
  flags->Add("--Mapper.filter_max_reproj_error", &o->max_reproj_error_px,
             "px; observations reprojecting further are filtered");
  flags->Add("--Mapper.filter_min_tri_angle", &o->min_tri_angle_deg,
             "deg; points triangulated at a smaller angle are filtered");
  flags->Add("--DeepAAT.refinement_num_rounds", &o->num_rounds,
             "Rounds of BA + filter + re-triangulate before the final BA");
  flags->AddDeprecated("--DeepAAT.ba_num_rounds", "--DeepAAT.refinement_num_rounds",
                       &o->num_rounds);
}

void AddGpsOutlierFlags(OptionFlags* flags, GpsOutlierOptions* o) {
  flags->Add("--DeepAAT.skip_gps_outliers", &o->skip,
             "1: keep every GPS prior (no outlier search after the first global BA)");
  flags->Add("--DeepAAT.gps_outlier_mad_factor", &o->mad_factor,
             "GPS outlier: residual > median + this x 1.4826 x MAD of the block's residuals");
  flags->Add("--DeepAAT.gps_outlier_min_threshold_m", &o->min_threshold_m,
             "GPS outlier: m; the threshold's floor");
  flags->AddDeprecated("--DeepAAT.gps_outlier_min_threshold",
                       "--DeepAAT.gps_outlier_min_threshold_m", &o->min_threshold_m);
}

void AddImageCheckFlags(OptionFlags* flags, ImageCheckOptions* o) {
  flags->Add("--Mapper.min_focal_length_ratio", &o->min_focal_length_ratio,
             "Image check (COLMAP's): a camera's focal length / larger side below this is bogus");
  flags->Add("--Mapper.max_focal_length_ratio", &o->max_focal_length_ratio,
             "Image check (COLMAP's): a camera's focal length / larger side above this is bogus");
  flags->Add("--Mapper.max_extra_param", &o->max_extra_param,
             "Image check (COLMAP's): a camera's distortion parameter above this in magnitude "
             "is bogus");
  flags->Add("--DeepAAT.max_mean_reproj_error_px", &o->max_mean_reproj_error_px,
             "Image check: mean reprojection error (px)");
  flags->AddDeprecated("--DeepAAT.max_image_reproj_error", "--DeepAAT.max_mean_reproj_error_px",
                       &o->max_mean_reproj_error_px);
  flags->Add("--DeepAAT.min_num_observations", &o->min_num_observations,
             "Image check: observations with a 3D point");
  flags->AddDeprecated("--DeepAAT.min_image_observations", "--DeepAAT.min_num_observations",
                       &o->min_num_observations);
  flags->Add("--DeepAAT.min_observation_spread", &o->min_observation_spread,
             "Image check: std of the observations' pixels along their weaker axis, as a "
             "fraction of the image's larger side");
  flags->AddDeprecated("--DeepAAT.min_image_observation_spread", "--DeepAAT.min_observation_spread",
                       &o->min_observation_spread);
  flags->Add("--DeepAAT.skip_pair_rotation_check", &o->skip_pair_rotation_check,
             "1: no image check of the rotation against its verified pairs");
  flags->Add("--DeepAAT.max_pair_rotation_disagreement_deg", &o->max_pair_rotation_disagreement_deg,
             "Image check: deg; fails when most of its verified pairs (and >= 2) disagree by more");
  flags->AddDeprecated("--DeepAAT.max_pair_rotation_disagreement",
                       "--DeepAAT.max_pair_rotation_disagreement_deg",
                       &o->max_pair_rotation_disagreement_deg);
}

// The settings MapperOptions shares between the stages, and its switches.
void AddSharedMapperFlags(OptionFlags* flags, MapperOptions* o) {
  flags->Add("--Mapper.num_threads", &o->num_threads, "Threads (-1: all cores)");
  flags->Add("--DeepAAT.gps_prior_sigma_m", &o->gps_prior_sigma_m,
             "GPS prior sigma (m) in the BA, for priors without a covariance");
  flags->AddDeprecated("--DeepAAT.gps_prior_sigma", "--DeepAAT.gps_prior_sigma_m",
                       &o->gps_prior_sigma_m);
  flags->Add("--DeepAAT.skip_gps_prior", &o->skip_gps_prior,
             "1: no GPS prior on the camera centres in the BA");
  flags->AddDeprecatedInverse("--DeepAAT.use_gps_prior", "--DeepAAT.skip_gps_prior",
                              &o->skip_gps_prior);
  flags->Add("--DeepAAT.skip_outlier_readmission", &o->skip_outlier_readmission,
             "1: the network's outlier decisions hold to the end (else, after the coarse BA, "
             "predicted outliers that fit the adjusted poses come back)");
  flags->AddDeprecatedInverse("--DeepAAT.readmit_outliers", "--DeepAAT.skip_outlier_readmission",
                              &o->skip_outlier_readmission);
  flags->Add("--DeepAAT.skip_classical_restart", &o->skip_classical_restart,
             "1: a network start that leaves images unregistered is not run again from "
             "gps_rotavg's start (else the run registering more is kept)");
  flags->AddDeprecatedInverse("--DeepAAT.restart_classically", "--DeepAAT.skip_classical_restart",
                              &o->skip_classical_restart);
  flags->Add("--DeepAAT.skip_camera_calibration", &o->calibration.skip,
             "1: a run registering under 90% of its initialised images is not made again "
             "through cameras whose radial distortion (0 in the database) is fitted to their "
             "pairs (else the run registering more is kept)");
  flags->AddDeprecatedInverse("--DeepAAT.calibrate_distortion", "--DeepAAT.skip_camera_calibration",
                              &o->calibration.skip);
}

}  // namespace

MapperFlags::MapperFlags(MapperMode mode) {
  options.mode = mode;
  // predict shows the network alone: its rotations are not overruled.
  if (mode == MapperMode::kPredict) options.pose_init.skip_rotation_guard = true;
}

OptionFlags AddMapperFlags(CLI::App* app, MapperFlags* f) {
  OptionFlags flags(app);
  MapperOptions& o = f->options;
  AddInputOutputFlags(&flags, f);
  AddSceneLoaderFlags(&flags, &o.scene);
  AddSharedMapperFlags(&flags, &o);
  AddClusteringFlags(&flags, &o.clustering);
  AddPoseInitFlags(&flags, &o.pose_init);
  AddInitialReconstructionFlags(&flags, &o.initial);
  AddGlobalRefinementFlags(&flags, &o.refinement);
  AddGpsOutlierFlags(&flags, &o.gps_outliers);
  AddImageCheckFlags(&flags, &o.checks);
  return flags;
}

void CheckMapperFlags(const OptionFlags& registry, const MapperFlags& flags) {
  registry.Check([&] { flags.options.Check(); });
}

MapperOptions ResolveMapperFlags(const MapperFlags& flags) {
  MapperOptions options = flags.options;
  if (!flags.image_list_path.empty())
    options.scene.image_names = ReadImageList(flags.image_list_path);
  return options;
}

bool ParseFlags(CLI::App* app, const std::vector<std::string>& args, int* code) {
  std::vector<std::string> reversed(args.rbegin(), args.rend());  // CLI11 takes them last first
  try {
    app->parse(reversed);
  } catch (const CLI::CallForHelp& help) {
    *code = app->exit(help);
    return false;
  } catch (const CLI::CallForAllHelp& help) {
    *code = app->exit(help);
    return false;
  } catch (const CLI::ParseError& error) {
    throw Error(error.what());
  }
  return true;
}

int RunMapperCommand(const std::vector<std::string>& args, MapperMode mode) {
  const bool predict = mode == MapperMode::kPredict;
  CLI::App app(predict ? "The network's raw result as a COLMAP model: predicted poses, tracks "
                         "triangulated from the predicted inliers, no bundle adjustment"
                       : "Aerial triangulation of a COLMAP database (replaces `colmap mapper`)",
               predict ? "predict" : "mapper");
  MapperFlags flags(mode);
  const OptionFlags registry = AddMapperFlags(&app, &flags);
  int code = 0;
  if (!ParseFlags(&app, args, &code)) return code;
  CheckMapperFlags(registry, flags);
  const MapperOptions options = ResolveMapperFlags(flags);
  if (predict && options.pose_init.type != PoseInitType::kNetwork) {
    std::printf("note: predict with --DeepAAT.pose_init %s writes the baseline's poses\n",
                PoseInitTypeName(options.pose_init.type).c_str());
  }
  const MapperReport report =
      RunMapperPipeline(options, flags.writer, flags.paths, registry.Values());
  std::cout << FormatMapperReport(report) << std::flush;
  return 0;
}

int RunMapperCommand(int argc, char** argv, MapperMode mode) {
  return RunMapperCommand(std::vector<std::string>(argv + 1, argv + argc), mode);
}

}  // namespace deepaat
