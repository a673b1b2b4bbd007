// `deepaat label --survey_path DIR --database_path DB [--output_path L]`:
// inlier labels for a COLMAP database made from the photos of a rendered
// survey (`deepaat simulate --Render.images 1`); rule in docs/simulator.md.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>

#include "colmap_ext/model_io.h"
#include "colmap_ext/util/error.h"
#include "mapper/cli/commands.h"
#include "mapper/sim/photo_labels.h"
#include "mapper/sim/simulation_options_io.h"

namespace deepaat {
namespace {

SimulationOptions ReadSurveyOptions(const std::string& survey_path) {
  const std::string path = survey_path + "/simulation.json";
  std::ifstream file(path);
  if (!file)
    throw Error(path +
                " not found: --survey_path must be a `deepaat simulate --Render.images 1` folder");
  std::stringstream text;
  text << file.rdbuf();
  SimulationOptions options = SimulationOptionsFromJson(text.str());
  if (!options.render.images) throw Error(path + ": not a rendered survey (Render.images is 0)");
  return options;
}

// The world is regenerated from the options: refuse a survey this build
// would regenerate differently (another simulator version).
void CheckSameTruth(const sim::SimulatedSurvey& survey, const std::string& survey_path) {
  const SparseModel reference = ReadModel(survey_path + "/reference");
  if (reference.images.size() != survey.images.size()) {
    throw Error(survey_path + "/reference does not match simulation.json");
  }
  for (size_t i = 0; i < survey.images.size(); ++i) {
    const double shift =
        (reference.images[i].ProjectionCenter() - survey.images[i].pose.Center()).norm();
    if (reference.images[i].name != survey.images[i].name || shift > 1e-6) {
      throw Error(survey_path +
                  ": this deepaat regenerates another survey from simulation.json "
                  "(made by another version?); render it again");
    }
  }
}

}  // namespace

int RunLabel(int argc, char** argv) {
  CLI::App app(
      "Inlier labels for a COLMAP database made from a rendered survey's photos "
      "(deepaat simulate --Render.images 1): 'image_id keypoint_index inlier' lines",
      "deepaat label");
  std::string survey_path, database_path, output_path;
  sim::PhotoLabelOptions options;
  app.add_option("--survey_path", survey_path,
                 "Rendered survey folder (simulation.json, reference/)")
      ->required();
  app.add_option("--database_path", database_path, "COLMAP database of its images (read only)")
      ->required();
  app.add_option("--output_path", output_path, "Labels file (default SURVEY/labels.txt)");
  app.add_option("--max_reprojection_error_px", options.max_reprojection_error_px,
                 "Agreement bound between the observations of a track")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  CLI11_PARSE(app, argc, argv);
  if (output_path.empty()) output_path = survey_path + "/labels.txt";
  if (!std::filesystem::is_regular_file(database_path)) throw Error(database_path + " not found");

  const SimulationOptions simulation = ReadSurveyOptions(survey_path);
  const sim::SimulatedSurvey survey = sim::SimulateSurvey(simulation);
  CheckSameTruth(survey, survey_path);
  const sim::SurveyRenderer renderer(survey);
  const sim::PhotoMatches matches = sim::ReadPhotoMatches(survey, database_path);
  sim::PhotoLabelStats stats;
  const std::vector<sim::PhotoLabel> labels =
      sim::LabelPhotoMatches(survey, renderer, matches, options, &stats);
  const std::string temp = output_path + ".partial-" + std::to_string(getpid());
  sim::WritePhotoLabels(labels, temp);
  std::filesystem::rename(temp, output_path);
  std::printf(
      "label: %zu tracks, %zu observations, %zu inliers (%.1f %%), %zu keypoints see the "
      "sky; wrote %s\n",
      stats.num_tracks, stats.num_observations, stats.num_inliers,
      100.0 * stats.num_inliers / std::max<size_t>(1, stats.num_observations),
      stats.num_without_surface, output_path.c_str());
  return 0;
}

}  // namespace deepaat
