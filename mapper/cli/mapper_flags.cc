#include "mapper/cli/mapper_flags.h"

#include <fstream>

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

// A stage's skip flag and the threshold whose old "<= 0" value still
// switches it off, which -h calls deprecated.
template <typename Threshold>
void AddStageFlags(CLI::App* app, const std::string& skip_flag, bool* skip,
                   const std::string& skip_help, const std::string& threshold_flag,
                   Threshold* threshold, const std::string& threshold_help) {
  app->add_option(skip_flag, *skip, skip_help)->capture_default_str();
  app->add_option(threshold_flag, *threshold,
                  threshold_help + " (<= 0: deprecated, use " + skip_flag + " 1)")
      ->capture_default_str();
}

void AddInputOutputFlags(CLI::App* app, MapperFlags* f) {
  app->add_option("--database_path", f->paths.database_path, "COLMAP database (read only)")
      ->required();
  app->add_option("--image_path", f->paths.image_path, "Image folder (for point colours)");
  app->add_option("--output_path", f->paths.output_path,
                  "Existing folder; models go to OUT/0, OUT/1...")
      ->required();
  app->add_option("--image_list_path", f->image_list_path, "Only reconstruct the images named here");
  app->add_option("--report_path", f->paths.report_path,
                  "Write the run report (JSON: timings, per-image outcome and reason, per-cluster "
                  "guard and network figures; docs/formats.md) to this file");
  app->add_option("--output_type", f->output_type, "BIN or TXT")->capture_default_str();
  app->add_option("--DeepAAT.output_frame", f->output_frame, "ENU (local metres) or ECEF")
      ->capture_default_str();
  app->add_option("--DeepAAT.write_rigs_frames", f->write_rigs_frames,
                  "Also write COLMAP 4's rigs.bin and frames.bin (BIN only; 0: COLMAP 3.8's "
                  "three files, which COLMAP 4 reads too)")
      ->capture_default_str();
}

// COLMAP's own mapper flags, with COLMAP's meaning.
void AddColmapMapperFlags(CLI::App* app, MapperFlags* f) {
  MapperOptions& o = f->options;
  BundleAdjustmentOptions& ba = o.refinement.bundle_adjustment;
  app->add_option("--Mapper.min_num_matches", o.scene.min_num_matches,
                  "Minimum inlier matches of a verified pair")->capture_default_str();
  app->add_option("--Mapper.num_threads", o.num_threads, "Threads (-1: all cores)")
      ->capture_default_str();
  app->add_option("--Mapper.ba_global_max_num_iterations", ba.max_num_iterations)
      ->capture_default_str();
  app->add_option("--Mapper.ba_refine_focal_length", f->refine_focal)->capture_default_str();
  app->add_option("--Mapper.ba_refine_principal_point", f->refine_principal)->capture_default_str();
  app->add_option("--Mapper.ba_refine_extra_params", f->refine_extra)->capture_default_str();
  app->add_option("--Mapper.filter_max_reproj_error", o.refinement.max_reproj_error_px)
      ->capture_default_str();
  app->add_option("--Mapper.filter_min_tri_angle", o.refinement.min_tri_angle_deg)
      ->capture_default_str();
  app->add_option("--Mapper.min_focal_length_ratio", o.checks.min_focal_length_ratio,
                  "Image check (COLMAP's): a camera's focal length / larger side below this is bogus")
      ->capture_default_str();
  app->add_option("--Mapper.max_focal_length_ratio", o.checks.max_focal_length_ratio,
                  "Image check (COLMAP's): a camera's focal length / larger side above this is bogus")
      ->capture_default_str();
  app->add_option("--Mapper.max_extra_param", o.checks.max_extra_param,
                  "Image check (COLMAP's): a camera's distortion parameter above this in magnitude "
                  "is bogus")
      ->capture_default_str();
}

void AddPoseInitFlags(CLI::App* app, MapperFlags* f) {
  PoseInitOptions& o = f->options.pose_init;
  app->add_option("--DeepAAT.pose_init", f->pose_init,
                  "network (the DeepAAT network), gps (GPS-only baseline: nadir, flight yaw) or "
                  "gps_rotavg (GPS centres, rotations averaged from the pairs)")
      ->capture_default_str();
  app->add_option("--DeepAAT.weights_path", o.weights_path,
                  "Network weights (default: " + DefaultWeightsPath() + ")");
  app->add_option("--DeepAAT.inlier_threshold", o.inlier_threshold,
                  "Observation kept iff its inlier score > this")->capture_default_str();
  AddStageFlags(app, "--DeepAAT.skip_rotation_guard", &o.skip_rotation_guard,
                "1: trust the network's rotations (no check against the averaged pair rotations)",
                "--DeepAAT.max_rotation_disagreement", &o.max_rotation_disagreement_deg,
                "Network rotations further (deg) from the averaged pair rotations are replaced");
  app->add_option("--DeepAAT.max_replaced_rotation_fraction", o.max_replaced_rotation_fraction,
                  "A cluster with more than this fraction of its network rotations contradicted "
                  "starts from gps_rotavg's initialisation instead (>= 1: never)")->capture_default_str();
  app->add_option("--DeepAAT.max_cluster_size", f->options.clustering.max_cluster_size,
                  "Images per network cluster (normalized-cut bisection)")->capture_default_str();
}

void AddAdjustmentFlags(CLI::App* app, MapperFlags* f) {
  MapperOptions& o = f->options;
  BundleAdjustmentOptions& ba = o.refinement.bundle_adjustment;
  app->add_option("--DeepAAT.gps_prior_sigma", f->gps_prior_sigma_m,
                  "GPS prior sigma (m) in the BA")->capture_default_str();
  app->add_option("--DeepAAT.use_gps_prior", f->use_gps_prior,
                  "GPS prior on camera centres in BA (0/1)")->capture_default_str();
  app->add_option("--DeepAAT.readmit_outliers", f->readmit_outliers,
                  "After the coarse BA, predicted outliers that fit the adjusted poses come back "
                  "(0: the network's decisions hold to the end)")->capture_default_str();
  app->add_option("--DeepAAT.restart_classically", f->restart_classically,
                  "A network start that leaves images unregistered is run again from "
                  "gps_rotavg's start; the run registering more is kept (0/1)")
      ->capture_default_str();
  app->add_option("--DeepAAT.calibrate_distortion", f->calibrate_distortion,
                  "A run registering under 90% of its initialised images is made again through "
                  "cameras whose radial distortion (0 in the database) is fitted to their pairs; "
                  "the run registering more is kept (0/1)")
      ->capture_default_str();
  app->add_option("--DeepAAT.ba_loss_function", f->loss_function,
                  "trivial, huber, cauchy, soft_l1")->capture_default_str();
  app->add_option("--DeepAAT.ba_trust_region", f->trust_region,
                  "dogleg, or levenberg_marquardt (COLMAP's; iterative solves always use it)")
      ->capture_default_str();
  app->add_option("--DeepAAT.ba_rms_tolerance", ba.rms_tolerance_px,
                  "px; a global BA stops when its RMS improves by less (0: Ceres' own stops)")
      ->capture_default_str();
  app->add_option("--DeepAAT.ba_loss_scale", ba.loss_scale_px, "Robust loss scale (px)")
      ->capture_default_str();
  app->add_option("--DeepAAT.ba_max_points_per_image", ba.max_points_per_image,
                  "Tracks per image in the joint BA (<= 0: all)")->capture_default_str();
  app->add_option("--DeepAAT.ba_sparse_max_images", ba.sparse_max_images,
                  "SPARSE_SCHUR up to this many images, then ITERATIVE_SCHUR")->capture_default_str();
  app->add_option("--DeepAAT.ba_num_rounds", o.refinement.num_rounds,
                  "Rounds of BA + filter + re-triangulate before the final BA")->capture_default_str();
  AddStageFlags(app, "--DeepAAT.skip_coarse_adjustment", &o.initial.skip_coarse_adjustment,
                "1: no coarse BA rounds; the global BA starts from the initial triangulation",
                "--DeepAAT.max_coarse_rounds", &o.initial.max_coarse_rounds,
                "Coarse BA rounds from the initial poses");
  app->add_option("--DeepAAT.coarse_hold_intrinsics_above", o.initial.hold_intrinsics_above_px,
                  "px; a coarse round starting from a larger median error holds focal length and "
                  "distortion (0: never)")
      ->capture_default_str();
}

void AddCheckFlags(CLI::App* app, MapperFlags* f) {
  ImageCheckOptions& checks = f->options.checks;
  GpsOutlierOptions& gps = f->options.gps_outliers;
  app->add_option("--DeepAAT.max_image_reproj_error", checks.max_mean_reproj_error_px,
                  "Image check: mean reprojection error (px)")->capture_default_str();
  app->add_option("--DeepAAT.min_image_observations", checks.min_num_observations,
                  "Image check: observations with a 3D point")->capture_default_str();
  app->add_option("--DeepAAT.min_image_observation_spread", checks.min_observation_spread,
                  "Image check: std of the observations' pixels along their weaker axis, as a "
                  "fraction of the image's larger side")->capture_default_str();
  AddStageFlags(app, "--DeepAAT.skip_pair_rotation_check", &checks.skip_pair_rotation_check,
                "1: no image check of the rotation against its verified pairs",
                "--DeepAAT.max_pair_rotation_disagreement",
                &checks.max_pair_rotation_disagreement_deg,
                "Image check: deg; fails when most of its verified pairs (and >= 2) disagree "
                "by more");
  app->add_option("--DeepAAT.skip_gps_outliers", gps.skip,
                  "1: keep every GPS prior (no outlier search after the first global BA)")
      ->capture_default_str();
  app->add_option("--DeepAAT.gps_outlier_mad_factor", gps.mad_factor,
                  "GPS outlier: residual > median + this x 1.4826 x MAD of the block's residuals")
      ->capture_default_str();
  app->add_option("--DeepAAT.gps_outlier_min_threshold", gps.min_threshold_m,
                  "GPS outlier: m; the threshold's floor")->capture_default_str();
}

}  // namespace

MapperFlags::MapperFlags(MapperMode mode) {
  options.mode = mode;
  // predict shows the network alone: its rotations are not overruled.
  if (mode == MapperMode::kPredict) options.pose_init.skip_rotation_guard = true;
  gps_prior_sigma_m = options.refinement.bundle_adjustment.gps_sigma_m;
}

void AddMapperFlags(CLI::App* app, MapperFlags* flags) {
  AddInputOutputFlags(app, flags);
  AddColmapMapperFlags(app, flags);
  AddPoseInitFlags(app, flags);
  AddAdjustmentFlags(app, flags);
  AddCheckFlags(app, flags);
}

ModelWriterOptions ResolveWriterFlags(const MapperFlags& flags) {
  ModelWriterOptions writer;
  writer.format = ParseModelFormat(flags.output_type);
  writer.frame = OutputFrameFromName(flags.output_frame);
  writer.write_rigs_and_frames = flags.write_rigs_frames != 0;
  return writer;
}

MapperOptions ResolveMapperFlags(const MapperFlags& flags) {
  MapperOptions options = flags.options;
  if (!flags.image_list_path.empty()) options.scene.image_names = ReadImageList(flags.image_list_path);
  options.pose_init.type = PoseInitTypeFromName(flags.pose_init);
  BundleAdjustmentOptions& ba = options.refinement.bundle_adjustment;
  ba.loss_function = LossFunctionTypeFromName(flags.loss_function);
  ba.trust_region = TrustRegionStrategyFromName(flags.trust_region);
  ba.refine_focal_length = flags.refine_focal != 0;
  ba.refine_principal_point = flags.refine_principal != 0;
  ba.refine_extra_params = flags.refine_extra != 0;
  options.use_gps_prior = flags.use_gps_prior != 0;
  options.readmit_outliers = flags.readmit_outliers != 0;
  options.restart_classically = flags.restart_classically != 0;
  options.calibration.skip = flags.calibrate_distortion == 0;
  options.refinement.triangulation.max_reproj_error_px = options.refinement.max_reproj_error_px;
  options.Propagate(flags.gps_prior_sigma_m);
  return options;
}

}  // namespace deepaat
