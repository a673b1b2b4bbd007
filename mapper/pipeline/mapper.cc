#include "mapper/pipeline/mapper.h"

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <sstream>
#include <unordered_set>

#include "colmap_ext/database.h"
#include "colmap_ext/error.h"
#include "mapper/pipeline/image_graph.h"
#include "mapper/pipeline/point_colors.h"
#include "network/blas_threads.h"

namespace deepaat {
namespace {

class StageTimer {
 public:
  explicit StageTimer(double* total) : total_(total), start_(std::chrono::steady_clock::now()) {}
  ~StageTimer() { *total_ += Seconds(); }
  double Seconds() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }

 private:
  double* total_;
  std::chrono::steady_clock::time_point start_;
};

void Log(const std::string& line) {
  std::printf("%s\n", line.c_str());
  std::fflush(stdout);
}

GpsPriors CollectGpsPriors(const Scene& scene) {
  GpsPriors gps;
  for (const SceneImage& image : scene.images) {
    if (image.has_gps) gps[image.image_id] = image.gps_enu;
    if (image.has_gps && image.has_gps_covariance) {
      gps.sqrt_information[image.image_id] = GpsSqrtInformation(image.gps_covariance);
    }
  }
  return gps;
}

std::vector<std::vector<uint32_t>> ToImageIds(const Scene& scene,
                                              const std::vector<std::vector<uint32_t>>& groups) {
  std::vector<std::vector<uint32_t>> ids(groups.size());
  for (size_t g = 0; g < groups.size(); ++g) {
    for (uint32_t i : groups[g]) ids[g].push_back(scene.images[i].image_id);
  }
  return ids;
}

std::string ModelFigures(const SparseModel& model) {
  std::ostringstream out;
  out << model.images.size() << " images, " << model.points3D.size() << " points, "
      << model.NumObservations() << " observations, mean track length "
      << model.MeanTrackLength() << ", mean reprojection error " << model.MeanReprojectionError()
      << " px";
  return out.str();
}

// Images of reconstructable components that are in no written model and
// were not rejected by the checks (e.g. no pose, or no point survived).
void LogUnreconstructedImages(const Scene& scene,
                              const std::vector<std::vector<uint32_t>>& components,
                              const MapperReport& report, size_t min_component_size) {
  std::unordered_set<std::string> accounted;
  for (const SparseModel& model : report.models) {
    for (const ModelImage& image : model.images) accounted.insert(image.name);
  }
  for (const ImageCheckResult& failed : report.failed_images) accounted.insert(failed.name);
  for (const auto& component : components) {
    if (component.size() < min_component_size) continue;  // reported with the clustering
    for (uint32_t i : component) {
      if (!accounted.count(scene.images[i].name)) {
        Log("  image " + scene.images[i].name +
            " left unregistered: no pose or no triangulated point survived");
      }
    }
  }
}

}  // namespace

MapperOptions::MapperOptions() {
  // Global BAs stop at 0.01 px of RMS change (dogleg; BundleAdjustmentOptions
  // says why that is enough): against 0.001 px the same centres and
  // rotations within 0.01 m / 0.01 deg of the truth on the held-out and
  // integration-test surveys, mean errors within 0.004 px; BA 18-25 % shorter
  // on odm_test_data and testerarm.
  refinement.bundle_adjustment.rms_tolerance_px = 0.01;
}

void MapperOptions::Propagate(double gps_prior_sigma_m) {
  initial.triangulation.num_threads = num_threads;
  initial.bundle_adjustment.num_threads = num_threads;
  refinement.triangulation.num_threads = num_threads;
  refinement.bundle_adjustment.num_threads = num_threads;
  initial.bundle_adjustment.gps_sigma_m = gps_prior_sigma_m;
  refinement.bundle_adjustment.gps_sigma_m = gps_prior_sigma_m;
  const BundleAdjustmentOptions& global = refinement.bundle_adjustment;
  BundleAdjustmentOptions& coarse = initial.bundle_adjustment;
  coarse.loss_function = global.loss_function;
  coarse.trust_region = global.trust_region;
  coarse.refine_focal_length = global.refine_focal_length;
  coarse.refine_principal_point = global.refine_principal_point;
  coarse.refine_extra_params = global.refine_extra_params;
  coarse.dense_max_images = global.dense_max_images;
  coarse.sparse_max_images = global.sparse_max_images;
}

MapperReport RunMapperPipeline(const MapperOptions& options, const MapperPaths& paths) {
  const auto start = std::chrono::steady_clock::now();
  MapperReport report;
  MapperTimings& time = report.timings;
  CheckOutputPath(paths.output_path);
  UseSingleThreadedBlas();  // whichever pose initialisation runs (network/blas_threads.h)

  // Everything that can reject the input happens before the long work.
  std::unique_ptr<PoseInitializer> initializer = CreatePoseInitializer(options.pose_init);
  Log("Pose initialisation: " + initializer->Describe());

  Scene scene;
  {
    StageTimer timer(&time.read_s);
    Log("Reading database " + paths.database_path);
    const Database database(paths.database_path);
    SceneLoaderOptions scene_options = options.scene;
    scene_options.load_descriptors = options.pose_init.type == PoseInitType::kNetwork;
    scene = LoadScene(database, scene_options);
  }
  CheckOutputOptions(options.output, scene.enu_frame);
  report.num_images = scene.images.size();
  report.num_tracks = scene.tracks.size();
  const Eigen::Vector3d origin = scene.enu_frame.origin_wgs84();
  char line[256];
  std::snprintf(line, sizeof(line),
                "  %zu images, %zu cameras, %zu verified pairs, %zu tracks, %zu observations "
                "(%.2f s)\n  ENU origin: latitude %.8f, longitude %.8f, altitude %.3f m",
                scene.images.size(), scene.cameras.size(), scene.image_pairs.size(),
                scene.tracks.size(), scene.NumObservations(), time.read_s, origin[0], origin[1],
                origin[2]);
  Log(line);
  if (scene.enu_frame.is_cartesian()) Log("  (CARTESIAN priors: the model is in their frame)");
  if (scene.images.size() < 2) {
    throw Error("database " + paths.database_path + " has " + std::to_string(scene.images.size()) +
                " usable image(s); at least 2 are needed");
  }
  if (scene.image_pairs.empty() || scene.tracks.empty()) {
    throw Error("database " + paths.database_path + " has no verified image pairs with >= " +
                std::to_string(options.scene.min_num_matches) +
                " inlier matches (run a matcher first, or lower --Mapper.min_num_matches)");
  }
  std::unique_ptr<PointColorReader> colors;
  if (options.extract_colors) {
    if (paths.image_path.empty() || !std::filesystem::is_directory(paths.image_path)) {
      Log("  warning: image path '" + paths.image_path + "' is not a folder; point colours skipped");
    } else {
      colors = std::make_unique<PointColorReader>(paths.image_path, scene);
    }
  }

  std::vector<std::vector<uint32_t>> components, clusters;
  {
    StageTimer timer(&time.clustering_s);
    const ImageGraph graph = BuildImageGraph(scene);
    components = ConnectedComponents(graph);
    ClusteringStats stats;
    clusters = ClusterImageGraph(graph, options.clustering, &stats);
    report.num_components = components.size();
    report.num_clusters = clusters.size();
    std::snprintf(line, sizeof(line),
                  "Clustering: %zu components, %zu clusters (max %d images, %zu bisections), "
                  "cut weight %.0f (%.3f s)",
                  components.size(), clusters.size(), options.clustering.max_cluster_size,
                  stats.num_bisections, stats.cut_weight, timer.Seconds());
    Log(line);
    for (const auto& component : components) {
      if (component.size() < options.output.min_num_images) {
        Log("  image " + scene.images[component.front()].name +
            " left unregistered: it shares no verified matches with other images");
      }
    }
  }

  InitialPoses initial;
  {
    StageTimer timer(&time.network_s);
    Log("Pose initialisation of " + std::to_string(clusters.size()) + " clusters");
    initial = InitializePoses(scene, clusters, options.num_threads, initializer.get());
    std::snprintf(line, sizeof(line), "  %zu of %zu scored observations predicted outliers (%.2f s)",
                  initial.num_outliers, initial.num_scored_observations, timer.Seconds());
    Log(line);
  }

  const GpsPriors gps = CollectGpsPriors(scene);
  const GpsPriors* gps_prior = options.use_gps_prior ? &gps : nullptr;
  const bool adjust = options.mode == MapperMode::kMapper;
  Log(adjust ? "Triangulation and coarse bundle adjustment" : "Triangulation (no BA)");
  InitialReconstructionSummary initial_summary;
  SparseModel model = BuildInitialReconstruction(scene, initial, options.initial, gps_prior,
                                                 adjust, &initial_summary);
  time.triangulation_s += initial_summary.triangulation_time_s;
  time.ba_s += initial_summary.adjustment_time_s;
  report.adjustments = initial_summary.coarse_adjustments;

  if (adjust) {
    Log("Global bundle adjustment over all " + std::to_string(model.images.size()) + " images");
    const auto ba_start = std::chrono::steady_clock::now();
    GlobalRefinementOptions refinement = options.refinement;
    refinement.log_adjustments = true;
    const GlobalRefinementSummary refined =
        RefineGlobally(refinement, &scene, options.readmit_outliers ? nullptr : &initial.keep,
                       gps_prior, &model);
    report.adjustments.insert(report.adjustments.end(), refined.adjustments.begin(),
                              refined.adjustments.end());
    std::snprintf(line, sizeof(line),
                  "  filtered %zu observations, %zu points; re-triangulated %zu points",
                  refined.num_filtered_observations, refined.num_filtered_points,
                  refined.num_retriangulated_points);
    Log(line);
    time.ba_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - ba_start).count();

    StageTimer timer(&time.checks_s);
    Log("Checking images");
    report.failed_images =
        CheckImages(options.checks, gps_prior, ToImageIds(scene, clusters), &model);
    Log("  " + std::to_string(report.failed_images.size()) + " images failed the checks");
  } else {
    model.UpdatePointErrors();
  }

  report.models = SplitModel(model, ToImageIds(scene, components), options.output.min_num_images);
  LogUnreconstructedImages(scene, components, report, options.output.min_num_images);
  if (report.models.empty()) {
    throw Error("no model could be reconstructed from " + paths.database_path +
                " (every image failed; see the log)");
  }
  if (colors != nullptr) {
    StageTimer timer(&time.colors_s);  // what is left of the background reading
    for (SparseModel& part : report.models) colors->Apply(&part);
  }
  {
    StageTimer timer(&time.write_s);
    for (SparseModel& part : report.models) SetFramesFromScene(scene, &part);
    report.model_paths =
        WriteModels(report.models, scene.enu_frame, paths.output_path, options.output);
    for (size_t k = 0; k < report.model_paths.size(); ++k) {
      Log("Wrote " + report.model_paths[k] + ": " + ModelFigures(report.models[k]));
    }
  }
  time.total_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return report;
}

std::string FormatMapperReport(const MapperReport& report) {
  const MapperTimings& t = report.timings;
  std::ostringstream out;
  char line[160];
  out << "Timing:\n";
  const std::pair<const char*, double> rows[] = {
      {"read + tracks", t.read_s},   {"clustering", t.clustering_s},
      {"network / pose init", t.network_s}, {"triangulation", t.triangulation_s},
      {"bundle adjustment", t.ba_s}, {"image checks", t.checks_s},
      {"point colours", t.colors_s}, {"write", t.write_s},
      {"total", t.total_s}};
  for (const auto& [name, seconds] : rows) {
    std::snprintf(line, sizeof(line), "  %-20s %9.3f s\n", name, seconds);
    out << line;
  }
  size_t images = 0, points = 0, observations = 0;
  double error_sum = 0.0;
  for (const SparseModel& model : report.models) {
    images += model.images.size();
    points += model.points3D.size();
    observations += model.NumObservations();
    error_sum += model.MeanReprojectionError() * model.points3D.size();
  }
  out << "Summary:\n";
  std::snprintf(line, sizeof(line), "  Models: %zu\n  Registered images: %zu / %zu\n",
                report.models.size(), images, report.num_images);
  out << line;
  std::snprintf(line, sizeof(line),
                "  Points: %zu\n  Observations: %zu\n  Mean track length: %.6f\n"
                "  Mean reprojection error: %.6f px\n",
                points, observations, points ? double(observations) / points : 0.0,
                points ? error_sum / points : 0.0);
  out << line;
  return out.str();
}

}  // namespace deepaat
