#pragma once
// The DeepAAT mapper on in-memory data, stage by stage (each stage has its
// own options; docs/architecture.md):
//   Scene (tracks; read by the caller)   mapper/scene/scene_loader.h
//   -> image graph -> components, clusters  image_graph.h, clustering.h
//   -> pose initialisation per cluster     pose_initializer.h (network | GPS)
//   -> drop predicted outliers, triangulate every track, coarse BA rounds
//                                          initial_reconstruction.h
//   -> one global BA (+ filter, re-triangulate, adjust)  mapper/pipeline/global_refinement.h
//   -> GPS outliers found from the images, re-placed, adjusted again
//                                          gps_outliers.h
//   -> per-image checks                    image_checks.h
//   -> one model per component             model_split.h
// The caller reads the database, colours the points and writes the models
// (mapper/cli/mapper_run.h). `deepaat predict` runs the same chain up to the
// initial triangulation (the network's raw result, no BA).
#include <memory>
#include <string>
#include <vector>

#include "mapper/pipeline/global_refinement.h"
#include "mapper/pipeline/gps_outliers.h"
#include "mapper/pipeline/image_checks.h"
#include "mapper/pipeline/initial_reconstruction.h"
#include "mapper/pipeline/mapper_report.h"
#include "mapper/pipeline/model_split.h"
#include "mapper/pipeline/pose_initializer.h"
#include "mapper/scene/scene_loader.h"
#include "mapper/sfm/camera_calibration.h"
#include "mapper/sfm/clustering.h"

namespace deepaat {

enum class MapperMode {
  kMapper,   // full pipeline
  kPredict,  // initial poses + triangulation from the predicted inliers, no BA
};

// Each stage's own settings live in its options struct; the settings all
// stages share (threads, GPS sigma, the global BA's loss and intrinsics for
// the coarse rounds) live here once, and the accessors below give each
// stage its options with them filled in (as GLOMAP's GlobalMapperOptions).
struct MapperOptions {
  MapperMode mode = MapperMode::kMapper;
  SceneLoaderOptions scene;
  // A run that lost most of its images is made again through cameras
  // calibrated from their pairs; skipped when the BA holds the extra params
  // (the user's camera).
  CameraCalibrationOptions calibration;
  ClusteringOptions clustering;
  PoseInitOptions pose_init;
  // Its bundle adjustment's loss function, refined intrinsics and solver
  // choice are the global one's (refinement.bundle_adjustment); its subset
  // and stop are its own.
  InitialReconstructionOptions initial;
  GlobalRefinementOptions refinement;
  GpsOutlierOptions gps_outliers;
  // Its pairs are estimated as the pose initialisation's
  // (pose_init.rotation_averaging.relative_pose).
  ImageCheckOptions checks;
  size_t min_model_size = 2;  // components with fewer registered images are not output
  // GPS prior on camera centres in every BA: sigma (m) for images whose
  // prior has no covariance; skip: no prior.
  double gps_prior_sigma_m = BundleAdjustmentOptions().gps_sigma_m;
  bool skip_gps_prior = false;
  // The network's outlier decisions clean the initial triangulation and the
  // coarse BA; afterwards a rejected observation may come back if it fits
  // the adjusted poses (the re-triangulation's checks decide, as COLMAP's
  // filter would). Skipped: the decisions hold to the end (the paper).
  bool skip_outlier_readmission = false;
  // A network start after which initialised images fail (the BA can slide
  // from rotations a few degrees off into a bogus camera: every image lost,
  // or a few and a worse model) is run again from gps_rotavg's start, and
  // the run registering more images is kept (the network's on a tie). Costs
  // a second run only then.
  bool skip_classical_restart = false;
  bool extract_colors = true;
  // Every stage's threads (<= 0: all cores); pose initialisation takes it
  // per run (InitializePoses).
  int num_threads = -1;

  // The stages' options with the shared settings filled in.
  CameraCalibrationOptions Calibration() const;
  InitialReconstructionOptions InitialReconstruction() const;
  GlobalRefinementOptions GlobalRefinement() const;
  ImageCheckOptions ImageChecks() const;

  // Throws InvalidOptionError (colmap_ext/util/option_check.h) naming the
  // first field with a bad value, in this struct or a stage's.
  void Check() const;
};

struct MapperResult {
  // One model per connected component with at least
  // min_model_size registered images, largest first, in the
  // scene's ENU frame, points uncoloured.
  std::vector<Reconstruction> models;
  MapperReport report;  // models' paths and I/O timings left to the caller
};

class Mapper {
 public:
  // Sets up the pose initialisation (the network's weights start loading on
  // a worker thread, overlapping the caller's database read); throws
  // deepaat::Error on bad options or weights before any work.
  explicit Mapper(const MapperOptions& options);
  ~Mapper();

  std::string DescribePoseInitialization() const;
  // The scene loader's options this mapper needs (descriptors for the
  // network only).
  SceneLoaderOptions SceneOptions() const;

  // Reconstructs `scene` (left as it is), progress in the log; after a run
  // that lost most images, a copy of it whose uncalibrated cameras take the
  // radial distortion their pairs show is reconstructed too
  // (camera_calibration.h), and the models carry the cameras of the run
  // kept. Throws deepaat::Error if the scene cannot be reconstructed (fewer
  // than 2 images, no verified pair) or no model survives; `source` names
  // the scene in those messages.
  MapperResult Solve(const Scene& scene, const std::string& source = "the scene");

 private:
  // SolveOnce, and for a network start that lost initialised images the
  // classical restart (unless skip_classical_restart).
  MapperResult SolveWithRestart(const Scene& scene);
  // A run that registered fewer than calibration.min_registered_fraction of
  // its initialised images is made again through cameras calibrated from
  // their pairs (camera_calibration.h), on a copy of the scene (the rare
  // path pays for it); the run registering more is kept.
  bool ShouldRecalibrate(const MapperResult& result) const;
  void RecalibrateAndSolve(const Scene& scene, MapperResult* result);
  // Solve without the classical restart; models may be empty.
  MapperResult SolveOnce(const Scene& scene);
  bool ShouldRestartClassically(const MapperResult& result) const;
  InitialPoses InitializeClusters(const Scene& scene,
                                  const std::vector<std::vector<uint32_t>>& clusters,
                                  MapperReport* report);
  // Triangulation, coarse rounds and (mode kMapper) global refinement and
  // image checks: the one model before it is split by component.
  Reconstruction Reconstruct(const Scene& scene, const InitialPoses& initial,
                             const std::vector<std::vector<uint32_t>>& clusters,
                             MapperReport* report) const;
  void RefineModel(const Scene& scene, const InitialPoses& initial, const GpsPriors* gps,
                   MapperReport* report, Reconstruction* model) const;

  MapperOptions options_;
  std::unique_ptr<PoseInitializer> initializer_;
};

}  // namespace deepaat
