// `deepaat bundle_adjuster --input_path IN --output_path OUT [options]`:
// COLMAP's bundle_adjuster on our BA (same flag names where COLMAP has
// them), so BA can be run and timed on any COLMAP model.
#include <CLI/CLI.hpp>

#include <filesystem>
#include <iostream>
#include <string>

#include "colmap_ext/util/error.h"
#include "colmap_ext/model_io.h"
#include "mapper/cli/commands.h"
#include "mapper/io/sparse_model_conversion.h"
#include "mapper/pipeline/global_refinement.h"
#include "colmap_ext/util/timer.h"

namespace deepaat {
namespace {

// COLMAP writes into an existing OUT; we write a sibling folder first and
// move the three files in, so an interrupted run leaves OUT as it was.
void WriteIntoExistingFolder(const Reconstruction& model, const std::string& output_path,
                             ModelFormat format) {
  namespace fs = std::filesystem;
  if (!fs::is_directory(output_path)) {
    throw Error("output path " + output_path + " does not exist (create it first, as for COLMAP)");
  }
  const fs::path staging = fs::path(output_path) / ".deepaat_bundle_adjuster_tmp";
  fs::remove_all(staging);
  fs::create_directories(staging);
  WriteModel(ToSparseModel(model), staging.string(), format);
  for (const fs::directory_entry& entry : fs::directory_iterator(staging)) {
    fs::rename(entry.path(), fs::path(output_path) / entry.path().filename());
  }
  fs::remove_all(staging);
}

// The command's flags, COLMAP's names.
struct BundleAdjusterFlags {
  std::string input_path, output_path;
  std::string output_type = "BIN", loss = "cauchy", trust_region = "dogleg";
  BundleAdjustmentOptions ba;
  bool refine_extrinsics = true;
  bool filter = false;
  double filter_max_reproj_error = 4.0, filter_min_tri_angle = 1.5;
};

void AddBundleAdjusterFlags(CLI::App* app, BundleAdjusterFlags* f) {
  BundleAdjustmentOptions& ba = f->ba;
  app->add_option("--input_path", f->input_path, "Input model folder")->required();
  app->add_option("--output_path", f->output_path, "Existing output folder")->required();
  app->add_option("--output_type", f->output_type, "BIN or TXT");
  app->add_option("--BundleAdjustment.max_num_iterations", ba.max_num_iterations);
  app->add_option("--BundleAdjustment.function_tolerance", ba.function_tolerance);
  app->add_option("--BundleAdjustment.gradient_tolerance", ba.gradient_tolerance);
  app->add_option("--BundleAdjustment.parameter_tolerance", ba.parameter_tolerance);
  app->add_option("--BundleAdjustment.refine_focal_length", ba.refine_focal_length);
  app->add_option("--BundleAdjustment.refine_principal_point", ba.refine_principal_point);
  app->add_option("--BundleAdjustment.refine_extra_params", ba.refine_extra_params);
  app->add_option("--BundleAdjustment.refine_extrinsics", f->refine_extrinsics);
  app->add_option("--BundleAdjustment.loss_function", f->loss, "trivial, huber, cauchy, soft_l1");
  app->add_option("--BundleAdjustment.loss_scale", ba.loss_scale_px, "Loss scale in pixels");
  app->add_option("--BundleAdjustment.trust_region", f->trust_region,
                  "dogleg or levenberg_marquardt (COLMAP's)");
  app->add_option("--BundleAdjustment.max_points_per_image", ba.max_points_per_image,
                  "Points per image in the joint problem (<= 0: all); the rest are refined "
                  "alone with the cameras fixed");
  app->add_option("--BundleAdjustment.max_observations_per_point", ba.max_observations_per_point,
                  "Observations of a point in the joint problem (<= 1: all)");
  app->add_option("--BundleAdjustment.dense_max_images", ba.dense_max_images,
                  "DENSE_SCHUR up to this many images");
  app->add_option("--BundleAdjustment.sparse_max_images", ba.sparse_max_images,
                  "SPARSE_SCHUR up to this many images, then ITERATIVE_SCHUR");
  app->add_option("--BundleAdjustment.rms_tolerance_px", ba.rms_tolerance_px,
                  "Stop when the RMS improves by less (0: off)");
  app->add_option("--BundleAdjustment.num_threads", ba.num_threads, "-1: all cores");
  app->add_option("--BundleAdjustment.print_progress", ba.print_progress);
  app->add_option("--BundleAdjustment.filter", f->filter,
                  "Then filter observations / points and adjust once more");
  app->add_option("--BundleAdjustment.filter_max_reproj_error", f->filter_max_reproj_error);
  app->add_option("--BundleAdjustment.filter_min_tri_angle", f->filter_min_tri_angle);
}

// One adjustment, or (--BundleAdjustment.filter) adjust, filter, adjust.
void Adjust(const BundleAdjusterFlags& flags, Reconstruction* model) {
  if (flags.filter) {
    GlobalRefinementOptions options;
    options.bundle_adjustment = flags.ba;
    options.max_reproj_error_px = flags.filter_max_reproj_error;
    options.min_tri_angle_deg = flags.filter_min_tri_angle;
    options.log_adjustments = true;
    const GlobalRefinementSummary summary =
        RefineGlobally(options, nullptr, nullptr, nullptr, model);
    std::cout << "Filtered " << summary.num_filtered_observations << " observations, "
              << summary.num_filtered_points << " points" << std::endl;
    return;
  }
  const BundleAdjustmentSummary summary = BundleAdjust(flags.ba, nullptr, model);
  std::cout << summary.ToString() << std::endl;
  if (!summary.success) throw Error("bundle adjustment failed: " + summary.message);
}

}  // namespace

int RunBundleAdjuster(int argc, char** argv) {
  CLI::App app("Bundle-adjusts a COLMAP sparse model (poses, points, intrinsics)",
               "bundle_adjuster");
  BundleAdjusterFlags flags;
  flags.ba.max_num_iterations = 100;
  AddBundleAdjusterFlags(&app, &flags);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& error) {
    return app.exit(error);
  }
  flags.ba.loss_function = LossFunctionTypeFromName(flags.loss);
  flags.ba.trust_region = TrustRegionStrategyFromName(flags.trust_region);
  flags.ba.refine_poses = flags.refine_extrinsics;
  const ModelFormat format = ParseModelFormat(flags.output_type);
  if (!std::filesystem::is_directory(flags.output_path)) {
    throw Error("output path " + flags.output_path +
                " does not exist (create it first, as for COLMAP)");
  }

  Reconstruction model = FromSparseModel(ReadModel(flags.input_path));
  model.UpdatePointErrors();
  std::cout << "Model: " << model.images.size() << " images, " << model.points3D.size()
            << " points, " << model.NumObservations() << " observations, mean reprojection "
            << "error " << model.MeanReprojectionError() << " px" << std::endl;
  const Timer timer;
  Adjust(flags, &model);
  const double seconds =
      timer.ElapsedSeconds();
  std::cout << "Bundle adjustment: " << seconds << " s; " << model.images.size() << " images, "
            << model.points3D.size() << " points, mean reprojection error "
            << model.MeanReprojectionError() << " px" << std::endl;
  WriteIntoExistingFolder(model, flags.output_path, format);
  return 0;
}

}  // namespace deepaat
