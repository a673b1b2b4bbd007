#include "mapper/pipeline/mapper.h"

#include <algorithm>
#include <cstdio>
#include <unordered_map>
#include <unordered_set>

#include "colmap_ext/util/error.h"
#include "colmap_ext/util/logging.h"
#include "colmap_ext/util/option_check.h"
#include "colmap_ext/util/timer.h"
#include "mapper/sfm/image_graph.h"

namespace deepaat {
namespace {

GpsPriors CollectGpsPriors(const Scene& scene) {
  GpsPriors gps;
  for (const SceneImage& image : scene.images) {
    if (!image.has_gps) continue;
    GpsPrior& prior = gps[image.image_id];
    prior.position = image.gps_enu;
    if (image.has_gps_covariance) {
      prior.has_sqrt_information = true;
      prior.sqrt_information = GpsSqrtInformation(image.gps_covariance);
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

void CheckReconstructable(const Scene& scene, const std::string& source, int min_num_matches) {
  if (scene.images.size() < 2) {
    throw Error(source + " has " + std::to_string(scene.images.size()) +
                " usable image(s); at least 2 are needed");
  }
  if (scene.image_pairs.empty() || scene.tracks.empty()) {
    throw Error(source + " has no verified image pairs with >= " + std::to_string(min_num_matches) +
                " inlier matches (run a matcher first, or lower --Mapper.min_num_matches)");
  }
}

// The match graph's connected components (one model each) and the
// network's clusters within them.
struct ImageGroups {
  std::vector<std::vector<uint32_t>> components, clusters;
};

// Components too small to be written leave their images unregistered with
// the reason logged here.
ImageGroups GroupImages(const Scene& scene, const MapperOptions& options, MapperReport* report) {
  ScopedTimer timer(&report->timings.clustering_s);
  ImageGroups groups;
  const ImageGraph graph = BuildImageGraph(scene);
  groups.components = ConnectedComponents(graph);
  ClusteringStats stats;
  groups.clusters = ClusterImageGraph(graph, options.clustering, &stats);
  report->num_components = groups.components.size();
  report->num_clusters = groups.clusters.size();
  char line[256];
  std::snprintf(line, sizeof(line),
                "Clustering: %zu components, %zu clusters (max %d images, %zu bisections), "
                "cut weight %.0f (%.3f s)",
                groups.components.size(), groups.clusters.size(),
                options.clustering.max_cluster_size, stats.num_bisections, stats.cut_weight,
                timer.ElapsedSeconds());
  LOG(INFO) << line;
  return groups;
}

void ReportIsolatedImages(const ImageGroups& groups, size_t min_num_images,
                          std::vector<ImageOutcome>* images) {
  for (const auto& component : groups.components) {
    if (component.size() >= min_num_images) continue;
    for (uint32_t i : component) {
      (*images)[i].reason = "it shares no verified matches with other images";
      LOG(INFO) << "  image " << (*images)[i].name << " left unregistered: " << (*images)[i].reason;
    }
  }
}

// Every scene image, unregistered until the models say otherwise.
std::vector<ImageOutcome> UnsettledImageOutcomes(const Scene& scene) {
  std::vector<ImageOutcome> images(scene.images.size());
  for (size_t i = 0; i < scene.images.size(); ++i) {
    images[i].name = scene.images[i].name;
    images[i].image_id = scene.images[i].image_id;
  }
  return images;
}

// Per image, the observations the pose initialisation judged outliers.
void AddRejectedObservations(const Scene& scene, const ObservationMask& keep,
                             std::vector<ImageOutcome>* images) {
  for (size_t t = 0; t < scene.tracks.size(); ++t) {
    const std::vector<TrackObservation>& observations = scene.tracks[t].observations;
    for (size_t k = 0; k < observations.size(); ++k) {
      if (keep[t][k]) continue;
      (*images)[observations[k].image_index].rejected_point2D_idxs.push_back(
          observations[k].point2D_idx);
    }
  }
  for (ImageOutcome& image : *images) {
    std::sort(image.rejected_point2D_idxs.begin(), image.rejected_point2D_idxs.end());
  }
}

std::vector<ClusterOutcome> ClusterOutcomes(const Scene& scene,
                                            const std::vector<std::vector<uint32_t>>& clusters,
                                            const InitialPoses& initial) {
  std::vector<ClusterOutcome> outcomes(clusters.size());
  for (size_t c = 0; c < clusters.size(); ++c) {
    ClusterOutcome& outcome = outcomes[c];
    const ClusterInitSummary& summary = initial.clusters[c];
    for (uint32_t i : clusters[c]) outcome.images.push_back(scene.images[i].name);
    for (uint32_t i : summary.replaced_rotations) {
      outcome.replaced_rotations.push_back(scene.images[i].name);
    }
    outcome.num_initialised = summary.num_initialised;
    outcome.num_scored_observations = summary.num_scored_observations;
    outcome.num_rejected_observations = summary.num_outliers;
    outcome.time_s = summary.time_s;
  }
  return outcomes;
}

// Marks the images the models hold; the others keep the reason already
// given (no matches, a failed check) or get the last one: in no model.
// Logs each image newly found unregistered.
void SettleImageOutcomes(const std::vector<Reconstruction>& models,
                         std::vector<ImageOutcome>* images) {
  std::unordered_map<uint32_t, int> model_of;
  for (size_t m = 0; m < models.size(); ++m) {
    for (const Image& image : models[m].images) model_of[image.image_id] = int(m);
  }
  for (ImageOutcome& image : *images) {
    const auto it = model_of.find(image.image_id);
    if (it != model_of.end()) {
      image.registered = true;
      image.model = it->second;
      image.reason.clear();
    } else if (image.reason.empty()) {
      image.reason = "no pose or no triangulated point survived";
      LOG(INFO) << "  image " << image.name << " left unregistered: " << image.reason;
    }
  }
}

// After the first global refinement: the priors the images contradict are
// dropped from `gps`, their images re-placed and the model refined again
// (gps_outliers.h); the outliers go into the report.
void RemoveGpsOutliersOf(const MapperOptions& options, const Scene& scene,
                         const InitialPoses& initial, GpsPriors* gps, MapperReport* report,
                         Reconstruction* model) {
  ScopedTimer timer(&report->timings.ba_s);
  GlobalRefinementOptions refinement = options.GlobalRefinement();
  refinement.log_adjustments = true;
  const GpsOutlierSummary outliers =
      RemoveGpsOutliers(options.gps_outliers, refinement, scene,
                        options.skip_outlier_readmission ? &initial.keep : nullptr, gps, model);
  report->gps_outliers = outliers.outliers;
  report->adjustments.insert(report->adjustments.end(), outliers.adjustments.begin(),
                             outliers.adjustments.end());
  const GpsResidualJudgement& last = outliers.last_round;
  char line[200];
  std::snprintf(line, sizeof(line),
                "  %zu GPS outliers (GPS vs resected centres: median %.2f m, MAD %.2f m, "
                "threshold %.1f m; %.2f s)",
                outliers.outliers.size(), last.median_m, last.mad_m, last.threshold_m,
                timer.ElapsedSeconds());
  LOG(INFO) << line;
}

}  // namespace

CameraCalibrationOptions MapperOptions::Calibration() const {
  CameraCalibrationOptions options = calibration;
  options.num_threads = num_threads;
  return options;
}

InitialReconstructionOptions MapperOptions::InitialReconstruction() const {
  InitialReconstructionOptions options = initial;
  options.triangulation.num_threads = num_threads;
  BundleAdjustmentOptions& coarse = options.bundle_adjustment;
  const BundleAdjustmentOptions& global = refinement.bundle_adjustment;
  coarse.num_threads = num_threads;
  coarse.gps_sigma_m = gps_prior_sigma_m;
  coarse.loss_function = global.loss_function;
  coarse.trust_region = global.trust_region;
  coarse.refine_focal_length = global.refine_focal_length;
  coarse.refine_principal_point = global.refine_principal_point;
  coarse.refine_extra_params = global.refine_extra_params;
  coarse.dense_max_images = global.dense_max_images;
  coarse.sparse_max_images = global.sparse_max_images;
  return options;
}

GlobalRefinementOptions MapperOptions::GlobalRefinement() const {
  GlobalRefinementOptions options = refinement;
  options.triangulation.num_threads = num_threads;
  options.bundle_adjustment.num_threads = num_threads;
  options.bundle_adjustment.gps_sigma_m = gps_prior_sigma_m;
  return options;
}

ImageCheckOptions MapperOptions::ImageChecks() const {
  ImageCheckOptions options = checks;
  options.num_threads = num_threads;
  options.pairs = pose_init.rotation_averaging.relative_pose;
  return options;
}

void MapperOptions::Check() const {
  scene.Check();
  calibration.Check();
  clustering.Check();
  pose_init.Check();
  initial.Check();
  refinement.Check();
  gps_outliers.Check();
  checks.Check();
  CheckOption(min_model_size >= 1, min_model_size, "min_model_size", ">= 1");
  CheckOption(IsFiniteAbove(gps_prior_sigma_m, 0), gps_prior_sigma_m, "gps_prior_sigma_m", "> 0");
}

Mapper::Mapper(const MapperOptions& options)
    : options_(options), initializer_(CreatePoseInitializer(options.pose_init)) {}

Mapper::~Mapper() = default;

std::string Mapper::DescribePoseInitialization() const { return initializer_->Describe(); }

SceneLoaderOptions Mapper::SceneOptions() const {
  SceneLoaderOptions scene = options_.scene;
  scene.load_descriptors = options_.pose_init.type == PoseInitType::kNetwork;
  return scene;
}

namespace {

size_t NumInitialisedImages(const MapperReport& report) {
  size_t initialised = 0;
  for (const ClusterOutcome& cluster : report.clusters) initialised += cluster.num_initialised;
  return initialised;
}

// Both runs' stage times, so that the breakdown adds up to the run's total.
void AddStageTimes(const MapperTimings& other, MapperTimings* timings) {
  timings->clustering_s += other.clustering_s;
  timings->network_s += other.network_s;
  timings->triangulation_s += other.triangulation_s;
  timings->ba_s += other.ba_s;
  timings->checks_s += other.checks_s;
}

}  // namespace

MapperResult Mapper::Solve(const Scene& scene, const std::string& source) {
  CheckReconstructable(scene, source, options_.scene.min_num_matches);
  MapperResult result = SolveWithRestart(scene);
  if (ShouldRecalibrate(result)) RecalibrateAndSolve(scene, &result);
  if (result.models.empty()) {
    throw Error("no model could be reconstructed from " + source +
                " (every image failed; see the log)");
  }
  return result;
}

MapperResult Mapper::SolveWithRestart(const Scene& scene) {
  MapperResult result = SolveOnce(scene);
  if (!ShouldRestartClassically(result)) return result;
  const size_t registered = result.report.NumRegisteredImages();
  LOG(INFO) << "The network start left " << NumInitialisedImages(result.report) - registered
            << " initialised images unregistered: running again from GPS centres and averaged "
               "pair rotations";
  MapperOptions classical_options = options_;
  classical_options.pose_init.type = PoseInitType::kGpsRotationAveraging;
  MapperResult classical = Mapper(classical_options).SolveOnce(scene);
  const size_t classical_registered = classical.report.NumRegisteredImages();
  const bool keep_classical = classical_registered > registered;
  LOG(INFO) << "  kept the " << (keep_classical ? "classical" : "network") << " start's run ("
            << classical_registered << " against " << registered << " images registered)";
  if (keep_classical) std::swap(result, classical);
  AddStageTimes(classical.report.timings, &result.report.timings);
  result.report.restarted_classically = true;
  result.report.kept_classical = keep_classical;
  return result;
}

bool Mapper::ShouldRecalibrate(const MapperResult& result) const {
  if (options_.calibration.skip || options_.mode != MapperMode::kMapper ||
      !options_.refinement.bundle_adjustment.refine_extra_params) {
    return false;
  }
  const size_t initialised = NumInitialisedImages(result.report);
  return double(result.report.NumRegisteredImages()) <
         options_.calibration.min_registered_fraction * double(initialised);
}

void Mapper::RecalibrateAndSolve(const Scene& scene, MapperResult* result) {
  Scene calibrated_scene = scene;
  double calibration_s = 0.0;
  std::vector<CameraCalibration> calibrations;
  {
    ScopedTimer timer(&calibration_s);
    LOG(INFO) << "Only " << result->report.NumRegisteredImages() << " of "
              << NumInitialisedImages(result->report)
              << " initialised images registered: calibrating the cameras' radial distortion "
                 "from their pairs";
    calibrations = CalibrateRadialDistortion(options_.Calibration(), &calibrated_scene);
    for (const CameraCalibration& c : calibrations) LOG(INFO) << "  " << FormatCameraCalibration(c);
  }
  const bool calibrated = std::any_of(calibrations.begin(), calibrations.end(),
                                      [](const CameraCalibration& c) { return c.applied; });
  if (calibrated) {
    LOG(INFO) << "  running again through the calibrated cameras";
    MapperResult recalibrated = SolveWithRestart(calibrated_scene);
    const size_t before = result->report.NumRegisteredImages();
    const size_t after = recalibrated.report.NumRegisteredImages();
    const bool keep = after > before;
    LOG(INFO) << "  kept the " << (keep ? "calibrated" : "database") << " cameras' run (" << after
              << " against " << before << " images registered)";
    if (keep) std::swap(*result, recalibrated);
    AddStageTimes(recalibrated.report.timings, &result->report.timings);
    result->report.kept_recalibrated = keep;
  }
  result->report.timings.calibration_s += calibration_s;
  result->report.camera_calibrations = calibrations;
}

bool Mapper::ShouldRestartClassically(const MapperResult& result) const {
  return !options_.skip_classical_restart && options_.mode == MapperMode::kMapper &&
         options_.pose_init.type == PoseInitType::kNetwork &&
         result.report.NumRegisteredImages() < NumInitialisedImages(result.report);
}

MapperResult Mapper::SolveOnce(const Scene& scene) {
  MapperResult result;
  MapperReport& report = result.report;
  report.num_images = scene.images.size();
  report.num_tracks = scene.tracks.size();
  const ImageGroups groups = GroupImages(scene, options_, &report);
  report.images = UnsettledImageOutcomes(scene);
  ReportIsolatedImages(groups, options_.min_model_size, &report.images);

  const InitialPoses initial = InitializeClusters(scene, groups.clusters, &report);
  AddRejectedObservations(scene, initial.keep, &report.images);
  report.clusters = ClusterOutcomes(scene, groups.clusters, initial);

  Reconstruction model = Reconstruct(scene, initial, groups.clusters, &report);
  result.models = SplitModel(model, ToImageIds(scene, groups.components), options_.min_model_size);
  SettleImageOutcomes(result.models, &report.images);
  for (const Reconstruction& part : result.models) report.models.push_back(FiguresOf(part));
  return result;
}

InitialPoses Mapper::InitializeClusters(const Scene& scene,
                                        const std::vector<std::vector<uint32_t>>& clusters,
                                        MapperReport* report) {
  ScopedTimer timer(&report->timings.network_s);
  LOG(INFO) << "Pose initialisation of " << clusters.size() << " clusters";
  InitialPoses initial = InitializePoses(scene, clusters, options_.num_threads, initializer_.get());
  char line[160];
  std::snprintf(line, sizeof(line), "  %zu of %zu scored observations predicted outliers (%.2f s)",
                initial.num_outliers, initial.num_scored_observations, timer.ElapsedSeconds());
  LOG(INFO) << line;
  return initial;
}

Reconstruction Mapper::Reconstruct(const Scene& scene, const InitialPoses& initial,
                                   const std::vector<std::vector<uint32_t>>& clusters,
                                   MapperReport* report) const {
  MapperTimings& time = report->timings;
  GpsPriors gps = CollectGpsPriors(scene);  // less the outliers the images find
  const GpsPriors* gps_prior = options_.skip_gps_prior ? nullptr : &gps;
  const bool adjust = options_.mode == MapperMode::kMapper;
  LOG(INFO) << (adjust ? "Triangulation and coarse bundle adjustment" : "Triangulation (no BA)");
  InitialReconstructionSummary initial_summary;
  InitialReconstructionOptions initial_options = options_.InitialReconstruction();
  initial_options.skip_coarse_adjustment |= !adjust;  // predict: the network's raw result
  Reconstruction model =
      BuildInitialReconstruction(scene, initial, initial_options, gps_prior, &initial_summary);
  time.triangulation_s += initial_summary.triangulation_time_s;
  time.ba_s += initial_summary.adjustment_time_s;
  report->adjustments = initial_summary.coarse_adjustments;
  if (!adjust) {
    model.UpdatePointErrors();
    return model;
  }
  RefineModel(scene, initial, gps_prior, report, &model);
  if (gps_prior != nullptr) {
    RemoveGpsOutliersOf(options_, scene, initial, &gps, report, &model);
  }

  ScopedTimer timer(&time.checks_s);
  LOG(INFO) << "Checking images";
  const std::vector<ImageCheckResult> failed =
      CheckImages(options_.ImageChecks(), scene, ToImageIds(scene, clusters), &model);
  LOG(INFO) << "  " << failed.size() << " images failed the checks";
  std::unordered_map<std::string, std::string> reason_of;
  for (const ImageCheckResult& image : failed) reason_of[image.name] = image.reason;
  for (ImageOutcome& image : report->images) {
    const auto it = reason_of.find(image.name);
    if (it != reason_of.end()) image.reason = it->second;
  }
  return model;
}

void Mapper::RefineModel(const Scene& scene, const InitialPoses& initial, const GpsPriors* gps,
                         MapperReport* report, Reconstruction* model) const {
  LOG(INFO) << "Global bundle adjustment over all " << model->images.size() << " images";
  ScopedTimer timer(&report->timings.ba_s);
  GlobalRefinementOptions refinement = options_.GlobalRefinement();
  refinement.log_adjustments = true;
  // With outliers readmitted the re-triangulation sees every observation
  // and its checks decide; otherwise the network's decisions stay.
  const GlobalRefinementSummary refined = RefineGlobally(
      refinement, &scene, options_.skip_outlier_readmission ? &initial.keep : nullptr, gps, model);
  report->adjustments.insert(report->adjustments.end(), refined.adjustments.begin(),
                             refined.adjustments.end());
  char line[160];
  std::snprintf(line, sizeof(line),
                "  filtered %zu observations, %zu points; re-triangulated %zu points",
                refined.num_filtered_observations, refined.num_filtered_points,
                refined.num_retriangulated_points);
  LOG(INFO) << line;
}

}  // namespace deepaat
