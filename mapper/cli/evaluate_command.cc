// `deepaat evaluate --model_path M --reference_path R [--database_path D]
// [--labels L] [--align 0|1] [--json]`: a model against a reference (ground
// truth or another reconstruction), and its inlier decisions against labels.
#include <CLI/CLI.hpp>
#include <iostream>
#include <string>

#include "colmap_ext/database.h"
#include "colmap_ext/model_io.h"
#include "colmap_ext/util/error.h"
#include "mapper/cli/commands.h"
#include "mapper/io/sparse_model_conversion.h"
#include "mapper/pipeline/evaluation.h"
#include "mapper/scene/scene_loader.h"

namespace deepaat {
namespace {

// Puts `reference` into the ENU frame of the database GPS (robust sim3 on
// camera centres, as `colmap model_aligner`), so errors come out in metres
// even for a reference in COLMAP's arbitrary frame.
void GeoreferenceToDatabase(const std::string& database_path, Reconstruction* reference) {
  const Database database(database_path);
  const std::vector<DatabaseImage> images = database.ReadAllImages();
  const GpsEnu gps = ConvertGpsToEnu(images, database_path);
  Reconstruction gps_model;  // images placed at their GPS positions
  for (const DatabaseImage& image : images) {
    const auto it = gps.positions.find(image.image_id);
    if (it == gps.positions.end()) continue;
    Image gps_image;
    gps_image.name = image.name;
    gps_image.SetPose(Eigen::Matrix3d::Identity(), -it->second);
    gps_model.images.push_back(gps_image);
  }
  Sim3 to_gps;
  RobustSim3Options robust;
  if (!AlignModels(*reference, gps_model, &robust, &to_gps)) {
    throw Error(database_path +
                ": cannot align the reference to the GPS priors (fewer than 3 "
                "reference images with GPS, or all on one line)");
  }
  TransformModel(to_gps, reference);
}

}  // namespace

int RunEvaluate(int argc, char** argv) {
  CLI::App app(
      "Compares a sparse model with a reference: registered images, points, "
      "reprojection error, camera position / rotation errors, inlier decisions",
      "evaluate");
  std::string model_path, reference_path, database_path, labels_path;
  int align = 1;
  bool json = false;
  app.add_option("--model_path", model_path, "Model to evaluate (COLMAP .bin or .txt)")->required();
  app.add_option("--reference_path", reference_path,
                 "Reference model (ground truth or e.g. colmap mapper's)")
      ->required();
  app.add_option("--database_path", database_path,
                 "Database whose GPS the reference is first aligned to (errors in metres "
                 "for a reference in COLMAP's arbitrary frame; ENU origin = mean GPS)");
  app.add_option("--labels", labels_path,
                 "Observation labels 'image_id keypoint_index inlier(0|1)' (simulator's "
                 "labels.txt): Acc/Pre/Rec/F1 of the model's inlier decisions");
  app.add_option("--align", align,
                 "1: sim3-align the model to the reference first; 0: same frame already")
      ->check(CLI::IsMember({0, 1}));
  app.add_flag("--json", json, "Print JSON (fixed keys) instead of the table");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& error) {
    return app.exit(error);
  }

  const Reconstruction model = FromSparseModel(ReadModel(model_path));
  Reconstruction reference = FromSparseModel(ReadModel(reference_path));
  if (!database_path.empty()) GeoreferenceToDatabase(database_path, &reference);
  std::vector<ObservationLabel> labels;
  if (!labels_path.empty()) labels = ReadObservationLabels(labels_path);

  EvaluationOptions options;
  options.align = align == 1;
  const EvaluationResult result =
      Evaluate(model, reference, options, labels_path.empty() ? nullptr : &labels);
  std::cout << (json ? EvaluationToJson(result) + "\n" : EvaluationToTable(result));
  return 0;
}

}  // namespace deepaat
