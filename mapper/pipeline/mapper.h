#pragma once
// The DeepAAT mapper, stage by stage (each stage has its own options):
//   database -> Scene (tracks)            mapper/scene/scene_loader.h
//   -> image graph -> components, clusters  image_graph.h, clustering.h
//   -> pose initialisation per cluster     pose_initializer.h (network | GPS)
//   -> drop predicted outliers, triangulate every track, coarse BA rounds
//                                          initial_reconstruction.h
//   -> one global BA (+ filter, re-triangulate, adjust)  mapper/sfm/global_refinement.h
//   -> per-image checks                    image_checks.h
//   -> colours, one model per component    point_colors.h, model_output.h
// `deepaat predict` runs the same chain up to the initial triangulation
// (the network's raw result, no BA).
#include <string>
#include <vector>

#include "mapper/pipeline/clustering.h"
#include "mapper/pipeline/image_checks.h"
#include "mapper/pipeline/initial_reconstruction.h"
#include "mapper/pipeline/model_output.h"
#include "mapper/pipeline/pose_initializer.h"
#include "mapper/scene/scene_loader.h"
#include "mapper/sfm/global_refinement.h"

namespace deepaat {

enum class MapperMode {
  kMapper,   // full pipeline
  kPredict,  // initial poses + triangulation from the predicted inliers, no BA
};

struct MapperOptions {
  MapperOptions();
  MapperMode mode = MapperMode::kMapper;
  SceneLoaderOptions scene;
  ClusteringOptions clustering;
  PoseInitOptions pose_init;
  InitialReconstructionOptions initial;
  GlobalRefinementOptions refinement;
  ImageCheckOptions checks;
  ModelOutputOptions output;
  bool use_gps_prior = true;  // GPS prior on camera centres in every BA
  // The network's outlier decisions clean the initial triangulation and the
  // coarse BA; afterwards a rejected observation may come back if it fits
  // the adjusted poses (the re-triangulation's checks decide, as COLMAP's
  // filter would). false: the decisions hold to the end (the paper).
  bool readmit_outliers = true;
  bool extract_colors = true;
  // Propagates to triangulation and BA; pose initialisation takes it per
  // run (InitializePoses).
  int num_threads = -1;

  // Copies num_threads and the GPS sigma into the stage options, and the
  // global BA's loss function, refined intrinsics and solver choice into the
  // coarse rounds' (whose subset and stop are their own).
  void Propagate(double gps_prior_sigma_m);
};

struct MapperPaths {
  std::string database_path;
  std::string image_path;   // for point colours; may be empty
  std::string output_path;  // must exist
};

struct MapperTimings {
  double read_s = 0, clustering_s = 0, network_s = 0, triangulation_s = 0, ba_s = 0,
         checks_s = 0, colors_s = 0, write_s = 0, total_s = 0;
};

struct MapperReport {
  size_t num_images = 0;        // in the scene
  size_t num_tracks = 0;
  size_t num_components = 0;
  size_t num_clusters = 0;
  std::vector<ImageCheckResult> failed_images;
  std::vector<SparseModel> models;  // as written: OUT/0, OUT/1, ...
  std::vector<std::string> model_paths;
  MapperTimings timings;
  std::vector<BundleAdjustmentSummary> adjustments;  // coarse + global, in order
};

// Runs everything and writes the models; progress goes to stdout.
// Throws deepaat::Error on bad input before anything is written.
MapperReport RunMapperPipeline(const MapperOptions& options, const MapperPaths& paths);

// The final timing breakdown and summary (model_analyzer figures).
std::string FormatMapperReport(const MapperReport& report);

}  // namespace deepaat
