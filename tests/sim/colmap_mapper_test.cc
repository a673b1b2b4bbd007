// Integration: `colmap mapper` reconstructs a simulated 60-image survey from
// our database; after a similarity alignment its camera centres agree with
// the ground truth to a small fraction of GSD x (flying height / base).
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <filesystem>

#include "colmap_ext/model_io.h"
#include "mapper/io/sparse_model_conversion.h"
#include "mapper/sfm/similarity_alignment.h"
#include "mapper/sim/survey_writer.h"
#include "tests/test_util.h"

namespace deepaat {
namespace {

namespace fs = std::filesystem;

TEST(SimulatorIntegration, ColmapMapperRecoversTheTrueCameraCentres) {
  test::TempDir temp;
  SimulationOptions options;
  options.num_images = 60;
  options.seed = 5;
  options.features.num_keypoints = 1000;  // fewer than the default, for speed
  const sim::SimulatedSurvey survey = sim::SimulateSurvey(options);
  const std::string dir = temp / "survey";
  sim::WriteSurvey(survey, dir, sim::WriteSurveyOptions{false});
  fs::create_directories(temp / "images");
  fs::create_directories(temp / "sparse");

  const auto start = std::chrono::steady_clock::now();
  const test::CommandResult result = test::RunCommand(
      "colmap mapper --database_path " + dir + "/database.db --image_path " + (temp / "images") +
      " --output_path " + (temp / "sparse") +
      " --Mapper.num_threads 2 --Mapper.ba_global_max_num_iterations 20"
      " --Mapper.ba_local_max_num_iterations 15 --Mapper.ba_global_images_ratio 1.3"
      " --Mapper.ba_global_points_ratio 1.3 --Mapper.ba_refine_principal_point 1");
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  ASSERT_EQ(result.exit_code, 0) << result.output;
  ASSERT_TRUE(fs::exists(temp / "sparse/0/images.bin")) << result.output;

  const Reconstruction colmap_model = ReadReconstruction(temp / "sparse/0");
  const Reconstruction truth = ReadReconstruction(dir + "/reference");
  Sim3 to_truth;
  ASSERT_TRUE(AlignModels(colmap_model, truth, nullptr, &to_truth));
  std::vector<Eigen::Vector3d> estimated, expected;
  CommonImageCenters(colmap_model, truth, &estimated, &expected);
  double sum_squared = 0.0, max_error = 0.0;
  Eigen::Vector3d axis_squared = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < estimated.size(); ++i) {
    const Eigen::Vector3d delta = to_truth.Apply(estimated[i]) - expected[i];
    axis_squared += delta.cwiseProduct(delta) / estimated.size();
    const double error = delta.norm();
    sum_squared += error * error;
    max_error = std::max(max_error, error);
  }
  const double rms = std::sqrt(sum_squared / estimated.size());
  const double gsd = options.flight.altitude_agl_m / options.camera.focal_length_px;
  const double height_base = options.flight.altitude_agl_m / survey.geometry.base_m;
  const double bound = gsd * height_base;
  std::cout << "colmap mapper: " << seconds << " s, " << colmap_model.images.size() << "/"
            << survey.images.size() << " images, " << colmap_model.points3D.size()
            << " points; camera centres after sim3: RMS " << rms << " m, max " << max_error
            << " m; GSD " << gsd << " m, GSD x H/B " << bound << " m (RMS = " << rms / bound
            << " of it); per axis (E, N, U) " << axis_squared.cwiseSqrt().transpose()
            << " m; focal " << colmap_model.cameras[0].params[0] << " (true "
            << survey.camera.params[0] << ", prior " << survey.prior_camera.params[0] << ")"
            << std::endl;
  EXPECT_GE(colmap_model.images.size(), survey.images.size() - 2);
  EXPECT_LT(rms, 0.25 * bound);
}

}  // namespace
}  // namespace deepaat
