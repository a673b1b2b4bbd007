// `deepaat bundle_adjuster --input_path IN --output_path OUT [options]`:
// COLMAP's bundle_adjuster on our BA (same flag names where COLMAP has
// them), so BA can be run and timed on any COLMAP model.
#include <CLI/CLI.hpp>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "colmap_ext/model_io.h"
#include "colmap_ext/util/error.h"
#include "colmap_ext/util/timer.h"
#include "mapper/cli/commands.h"
#include "mapper/cli/mapper_flags.h"
#include "mapper/cli/option_flags.h"
#include "mapper/io/sparse_model_conversion.h"
#include "mapper/pipeline/global_refinement.h"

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
  BundleAdjusterFlags() { ba.max_num_iterations = 100; }
  std::string input_path, output_path;
  ModelFormat output_type = ModelFormat::kBinary;
  BundleAdjustmentOptions ba;
  bool filter = false;
  double filter_max_reproj_error = 4.0, filter_min_tri_angle = 1.5;

  void Check() const {
    ba.Check();
    CheckOption(IsFiniteAbove(filter_max_reproj_error, 0), filter_max_reproj_error,
                "filter_max_reproj_error", "> 0");
    CheckOption(IsFiniteAtLeast(filter_min_tri_angle, 0), filter_min_tri_angle,
                "filter_min_tri_angle", ">= 0");
  }
};

OptionFlags AddBundleAdjusterFlags(CLI::App* app, BundleAdjusterFlags* f) {
  OptionFlags flags(app);
  flags.Add("--input_path", &f->input_path, "Input model folder")
      ->required()
      ->check(CLI::ExistingDirectory);
  flags.Add("--output_path", &f->output_path, "Existing output folder")
      ->required()
      ->check(CLI::ExistingDirectory);
  flags.AddNamed<ModelFormat>(
      "--output_type", &f->output_type, ParseModelFormat,
      [](ModelFormat format) { return std::string(format == ModelFormat::kText ? "TXT" : "BIN"); },
      "BIN or TXT");
  AddBundleAdjustmentFlags(&flags, BundleAdjustmentFlagStyle::kBundleAdjuster, &f->ba);
  flags.Add("--BundleAdjustment.refine_extrinsics", &f->ba.refine_poses, "Refine the poses");
  flags.Add("--BundleAdjustment.num_threads", &f->ba.num_threads, "-1: all cores");
  flags.Add("--BundleAdjustment.filter", &f->filter,
            "Then filter observations / points and adjust once more");
  flags.Add("--BundleAdjustment.filter_max_reproj_error", &f->filter_max_reproj_error,
            "px; the filter's reprojection error");
  flags.Add("--BundleAdjustment.filter_min_tri_angle", &f->filter_min_tri_angle,
            "deg; the filter's triangulation angle");
  return flags;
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
  const OptionFlags registry = AddBundleAdjusterFlags(&app, &flags);
  int code = 0;
  if (!ParseFlags(&app, std::vector<std::string>(argv + 1, argv + argc), &code)) return code;
  registry.Check([&] { flags.Check(); });
  const ModelFormat format = flags.output_type;

  Reconstruction model = FromSparseModel(ReadModel(flags.input_path));
  model.UpdatePointErrors();
  std::cout << "Model: " << model.images.size() << " images, " << model.points3D.size()
            << " points, " << model.NumObservations() << " observations, mean reprojection "
            << "error " << model.MeanReprojectionError() << " px" << std::endl;
  const Timer timer;
  Adjust(flags, &model);
  const double seconds = timer.ElapsedSeconds();
  std::cout << "Bundle adjustment: " << seconds << " s; " << model.images.size() << " images, "
            << model.points3D.size() << " points, mean reprojection error "
            << model.MeanReprojectionError() << " px" << std::endl;
  WriteIntoExistingFolder(model, flags.output_path, format);
  return 0;
}

}  // namespace deepaat
