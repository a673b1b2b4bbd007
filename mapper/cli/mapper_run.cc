#include "mapper/cli/mapper_run.h"

#include <cstdio>
#include <filesystem>
#include <memory>

#include "colmap_ext/database.h"
#include "colmap_ext/util/error.h"
#include "colmap_ext/util/logging.h"
#include "colmap_ext/util/timer.h"
#include "mapper/io/point_colors.h"
#include "network/blas_threads.h"

namespace deepaat {
namespace {

// The lines a user or script reads (stdout); progress goes to the log.
void PrintLine(const std::string& line) {
  std::printf("%s\n", line.c_str());
  std::fflush(stdout);
}

// The report's folder must exist: found out before the work, not after.
void CheckReportPath(const std::string& path) {
  if (path.empty()) return;
  const std::filesystem::path parent = std::filesystem::path(path).parent_path();
  if (!parent.empty() && !std::filesystem::is_directory(parent)) {
    throw Error("report path " + path + ": folder " + parent.string() + " does not exist");
  }
}

Scene ReadScene(const std::string& database_path, const SceneLoaderOptions& options,
                double* seconds) {
  const Timer timer;
  LOG(INFO) << "Reading database " << database_path;
  const Database database(database_path);
  Scene scene = LoadScene(database, options);
  *seconds = timer.ElapsedSeconds();
  const Eigen::Vector3d origin = scene.enu_frame.origin_wgs84();
  char line[256];
  std::snprintf(line, sizeof(line),
                "  %zu images, %zu cameras, %zu verified pairs, %zu tracks, %zu observations "
                "(%.2f s)",
                scene.images.size(), scene.cameras.size(), scene.image_pairs.size(),
                scene.tracks.size(), scene.NumObservations(), *seconds);
  LOG(INFO) << line;
  std::snprintf(line, sizeof(line), "  ENU origin: latitude %.8f, longitude %.8f, altitude %.3f m",
                origin[0], origin[1], origin[2]);
  LOG(INFO) << line;
  if (scene.enu_frame.is_cartesian()) {
    LOG(INFO) << "  (CARTESIAN priors: the model is in their frame)";
  }
  return scene;
}

// Starts decoding the images in the background (they are needed only at
// the end); nullptr without an image folder.
std::unique_ptr<PointColorReader> StartColorReader(const MapperOptions& options,
                                                   const std::string& image_path,
                                                   const Scene& scene) {
  if (!options.extract_colors) return nullptr;
  if (image_path.empty() || !std::filesystem::is_directory(image_path)) {
    LOG(WARNING) << "image path '" << image_path << "' is not a folder; point colours skipped";
    return nullptr;
  }
  return std::make_unique<PointColorReader>(image_path, scene);
}

}  // namespace

MapperReport RunMapperPipeline(
    const MapperOptions& options, const ModelWriterOptions& writer, const MapperPaths& paths,
    const std::vector<std::pair<std::string, std::string>>& flag_values) {
  const Timer timer;
  CheckOutputPath(paths.output_path);
  CheckReportPath(paths.report_path);
  UseSingleThreadedBlas();  // whichever pose initialisation runs (network/blas_threads.h)

  // Everything that can reject the input happens before the long work.
  Mapper mapper(options);
  LOG(INFO) << "Pose initialisation: " << mapper.DescribePoseInitialization();
  double read_s = 0.0;
  Scene scene = ReadScene(paths.database_path, mapper.SceneOptions(), &read_s);
  CheckModelWriterOptions(writer, scene.enu_frame);
  const std::unique_ptr<PointColorReader> colors =
      StartColorReader(options, paths.image_path, scene);

  MapperResult result = mapper.Solve(scene, "database " + paths.database_path);
  MapperReport& report = result.report;
  report.options = flag_values;
  report.timings.read_s = read_s;
  if (colors != nullptr) {
    const Timer colors_timer;
    for (Reconstruction& model : result.models) colors->Apply(&model);
    report.timings.colors_s = colors_timer.ElapsedSeconds();
  }
  const Timer write_timer;
  for (Reconstruction& part : result.models) SetFramesFromScene(scene, &part);
  const std::vector<std::string> written =
      WriteModels(result.models, scene.enu_frame, paths.output_path, writer);
  for (size_t k = 0; k < written.size(); ++k) {
    report.models[k].path = written[k];
    PrintLine("Wrote " + written[k] + ": " + FormatModelFigures(report.models[k]));
  }
  report.timings.write_s = write_timer.ElapsedSeconds();
  report.timings.total_s = timer.ElapsedSeconds();
  if (!paths.report_path.empty()) WriteMapperReport(report, paths.report_path);
  return report;
}

}  // namespace deepaat
