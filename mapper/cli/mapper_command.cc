// `deepaat mapper --database_path DB --image_path IMAGES --output_path OUT`:
// the drop-in replacement for `colmap mapper` (flags in COLMAP style, our
// own under --DeepAAT.*). Also hosts the flag parsing `deepaat predict`
// shares (mapper_flags.h).
#include <CLI/CLI.hpp>

#include <cstdio>
#include <fstream>
#include <iostream>
#include <string>

#include "colmap_ext/error.h"
#include "mapper/cli/commands.h"
#include "mapper/cli/mapper_flags.h"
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

}  // namespace

int RunMapperCommand(int argc, char** argv, MapperMode mode) {
  const bool predict = mode == MapperMode::kPredict;
  CLI::App app(predict ? "The network's raw result as a COLMAP model: predicted poses, tracks "
                         "triangulated from the predicted inliers, no bundle adjustment"
                       : "Aerial triangulation of a COLMAP database (replaces `colmap mapper`)",
               predict ? "predict" : "mapper");
  MapperOptions options;
  options.mode = mode;
  // predict shows the network alone: its rotations are not overruled.
  if (predict) options.pose_init.max_rotation_disagreement_deg = 0.0;
  MapperPaths paths;
  std::string image_list_path, output_type = "BIN", output_frame = "ENU", pose_init = "network",
              loss_function = "cauchy", trust_region = "dogleg";
  double gps_prior_sigma = options.refinement.bundle_adjustment.gps_sigma_m;
  int refine_focal = 1, refine_principal = 0, refine_extra = 1, use_gps_prior = 1,
      readmit_outliers = 1, write_rigs_frames = 0;
  BundleAdjustmentOptions& ba = options.refinement.bundle_adjustment;

  app.add_option("--database_path", paths.database_path, "COLMAP database (read only)")->required();
  app.add_option("--image_path", paths.image_path, "Image folder (for point colours)");
  app.add_option("--output_path", paths.output_path, "Existing folder; models go to OUT/0, OUT/1...")
      ->required();
  app.add_option("--image_list_path", image_list_path, "Only reconstruct the images named here");
  app.add_option("--report_path", paths.report_path,
                 "Write the run report (JSON: timings, per-image outcome and reason, per-cluster "
                 "guard and network figures; docs/formats.md) to this file");
  app.add_option("--output_type", output_type, "BIN or TXT")->capture_default_str();
  app.add_option("--Mapper.min_num_matches", options.scene.min_num_matches,
                 "Minimum inlier matches of a verified pair")->capture_default_str();
  app.add_option("--Mapper.num_threads", options.num_threads, "Threads (-1: all cores)")
      ->capture_default_str();
  app.add_option("--Mapper.ba_global_max_num_iterations", ba.max_num_iterations)->capture_default_str();
  app.add_option("--Mapper.ba_refine_focal_length", refine_focal)->capture_default_str();
  app.add_option("--Mapper.ba_refine_principal_point", refine_principal)->capture_default_str();
  app.add_option("--Mapper.ba_refine_extra_params", refine_extra)->capture_default_str();
  app.add_option("--Mapper.filter_max_reproj_error", options.refinement.max_reproj_error_px)
      ->capture_default_str();
  app.add_option("--Mapper.filter_min_tri_angle", options.refinement.min_tri_angle_deg)
      ->capture_default_str();
  app.add_option("--DeepAAT.pose_init", pose_init,
                 "network (the DeepAAT network), gps (GPS-only baseline: nadir, flight yaw) or gps_rotavg (GPS centres, rotations averaged from the pairs)")->capture_default_str();
  app.add_option("--DeepAAT.weights_path", options.pose_init.weights_path,
                 "Network weights (default: " + DefaultWeightsPath() + ")");
  app.add_option("--DeepAAT.inlier_threshold", options.pose_init.inlier_threshold,
                 "Observation kept iff its inlier score > this")->capture_default_str();
  app.add_option("--DeepAAT.max_rotation_disagreement", options.pose_init.max_rotation_disagreement_deg,
                 "Network rotations further (deg) from the averaged pair rotations are replaced "
                 "(<= 0: trust the network)")->capture_default_str();
  app.add_option("--DeepAAT.max_cluster_size", options.clustering.max_cluster_size,
                 "Images per network cluster (normalized-cut bisection)")->capture_default_str();
  app.add_option("--DeepAAT.gps_prior_sigma", gps_prior_sigma, "GPS prior sigma (m) in the BA")
      ->capture_default_str();
  app.add_option("--DeepAAT.use_gps_prior", use_gps_prior, "GPS prior on camera centres in BA (0/1)")
      ->capture_default_str();
  app.add_option("--DeepAAT.readmit_outliers", readmit_outliers,
                 "After the coarse BA, predicted outliers that fit the adjusted poses come back "
                 "(0: the network's decisions hold to the end)")
      ->capture_default_str();
  app.add_option("--DeepAAT.output_frame", output_frame, "ENU (local metres) or ECEF")
      ->capture_default_str();
  app.add_option("--DeepAAT.write_rigs_frames", write_rigs_frames,
                 "Also write COLMAP 4's rigs.bin and frames.bin (BIN only; 0: COLMAP 3.8's "
                 "three files, which COLMAP 4 reads too)")
      ->capture_default_str();
  app.add_option("--DeepAAT.ba_loss_function", loss_function, "trivial, huber, cauchy, soft_l1")
      ->capture_default_str();
  app.add_option("--DeepAAT.ba_trust_region", trust_region,
                 "dogleg, or levenberg_marquardt (COLMAP's; iterative solves always use it)")
      ->capture_default_str();
  app.add_option("--DeepAAT.ba_rms_tolerance", ba.rms_tolerance_px,
                 "px; a global BA stops when its RMS improves by less (0: Ceres' own stops)")
      ->capture_default_str();
  app.add_option("--DeepAAT.ba_loss_scale", ba.loss_scale_px, "Robust loss scale (px)")
      ->capture_default_str();
  app.add_option("--DeepAAT.ba_max_points_per_image", ba.max_points_per_image,
                 "Tracks per image in the joint BA (<= 0: all)")->capture_default_str();
  app.add_option("--DeepAAT.ba_sparse_max_images", ba.sparse_max_images,
                 "SPARSE_SCHUR up to this many images, then ITERATIVE_SCHUR")->capture_default_str();
  app.add_option("--DeepAAT.ba_num_rounds", options.refinement.num_rounds,
                 "Rounds of BA + filter + re-triangulate before the final BA")->capture_default_str();
  app.add_option("--DeepAAT.max_coarse_rounds", options.initial.max_coarse_rounds,
                 "Coarse BA rounds from the initial poses")->capture_default_str();
  app.add_option("--DeepAAT.max_image_reproj_error", options.checks.max_mean_reproj_error_px,
                 "Image check: mean reprojection error (px)")->capture_default_str();
  app.add_option("--DeepAAT.min_image_observations", options.checks.min_num_observations,
                 "Image check: observations with a 3D point")->capture_default_str();
  app.add_option("--DeepAAT.min_image_observation_spread", options.checks.min_observation_spread,
                 "Image check: std of the observations' pixels along their weaker axis, as a "
                 "fraction of the image's larger side")->capture_default_str();
  app.add_option("--DeepAAT.max_pair_rotation_disagreement",
                 options.checks.max_pair_rotation_disagreement_deg,
                 "Image check: deg; fails when most of its verified pairs (and >= 2) disagree by "
                 "more (<= 0: off)")->capture_default_str();
  app.add_option("--DeepAAT.skip_gps_outliers", options.gps_outliers.skip,
                 "1: keep every GPS prior (no outlier search after the first global BA)")
      ->capture_default_str();
  app.add_option("--DeepAAT.gps_outlier_mad_factor", options.gps_outliers.mad_factor,
                 "GPS outlier: residual > median + this x 1.4826 x MAD of the block's residuals")
      ->capture_default_str();
  app.add_option("--DeepAAT.gps_outlier_min_threshold", options.gps_outliers.min_threshold_m,
                 "GPS outlier: m; the threshold's floor")->capture_default_str();
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& error) {
    return app.exit(error);
  }

  if (!image_list_path.empty()) options.scene.image_names = ReadImageList(image_list_path);
  options.output.format = ParseModelFormat(output_type);
  options.output.frame = OutputFrameFromName(output_frame);
  options.output.write_rigs_and_frames = write_rigs_frames != 0;
  options.pose_init.type = PoseInitTypeFromName(pose_init);
  if (predict && options.pose_init.type != PoseInitType::kNetwork) {
    std::printf("note: predict with --DeepAAT.pose_init %s writes the baseline's poses\n",
                pose_init.c_str());
  }
  ba.loss_function = LossFunctionTypeFromName(loss_function);
  ba.trust_region = TrustRegionStrategyFromName(trust_region);
  ba.refine_focal_length = refine_focal != 0;
  ba.refine_principal_point = refine_principal != 0;
  ba.refine_extra_params = refine_extra != 0;
  options.use_gps_prior = use_gps_prior != 0;
  options.readmit_outliers = readmit_outliers != 0;
  options.refinement.triangulation.max_reproj_error_px = options.refinement.max_reproj_error_px;
  options.Propagate(gps_prior_sigma);

  const MapperReport report = RunMapperPipeline(options, paths);
  std::cout << FormatMapperReport(report) << std::flush;
  return 0;
}

int RunMapper(int argc, char** argv) { return RunMapperCommand(argc, argv, MapperMode::kMapper); }

}  // namespace deepaat
