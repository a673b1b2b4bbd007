// `deepaat mapper` on the real UAV sets of ../shared/data (skipped when
// absent) against their `colmap mapper` reference: registered images >=
// COLMAP's, mean reprojection error <= COLMAP's + 0.05 px, camera centres
// agreeing after similarity alignment. Figures are printed per set.
#include <gtest/gtest.h>

#include <filesystem>
#include <regex>

#include "mapper/io/sparse_model_conversion.h"
#include "mapper/pipeline/evaluation.h"
#include "mapper/pipeline/global_refinement.h"
#include "network/pose_network.h"
#include "tests/pipeline/pipeline_test_util.h"

namespace deepaat {
namespace {

namespace fs = std::filesystem;

struct RealSetCase {
  const char* name;
  const char* pose_init;
};

void PrintTo(const RealSetCase& param, std::ostream* out) {
  *out << param.name << " " << param.pose_init;
}

class MapperRealData : public ::testing::TestWithParam<RealSetCase> {};

TEST_P(MapperRealData, MatchesColmapReference) {
  const RealSetCase param = GetParam();
  DEEPAAT_REQUIRE_SHARED_DATA_SET(dir, param.name);
  if (std::string(param.pose_init) == "network" && !fs::exists(DefaultWeightsPath())) {
    GTEST_SKIP() << "no shipped weights at " << DefaultWeightsPath();
  }
  test::TempDir temp;
  const std::string out = temp / "out";
  fs::create_directories(out);
  const test::CommandResult run = test::RunCommand(
      test::DeepaatBinary() + " mapper --database_path " + dir + "/database.db --image_path " +
      dir + "/images --output_path " + out + " --DeepAAT.pose_init " + param.pose_init);
  ASSERT_EQ(run.exit_code, 0) << run.output;
  const Reconstruction model = ReadReconstruction(out + "/0");
  const Reconstruction reference = ReadReconstruction(dir + "/reference");
  const EvaluationResult result = Evaluate(model, reference, EvaluationOptions());
  const double reference_error = reference.MeanReprojectionError();
  // Errors are in the reference's arbitrary units; the alignment's scale
  // maps our metres to them, so dividing by it reads metres.
  const double metres = result.position_error_m.mean / result.model_to_reference.scale;
  std::printf(
      "[ figures  ] %s (%s): registered %zu (COLMAP %zu), points %zu (COLMAP %zu), "
      "reprojection %.3f px (COLMAP %.3f), centres %.3f m mean after sim3, "
      "rotations %.3f deg\n",
      param.name, param.pose_init, model.images.size(), reference.images.size(),
      model.points3D.size(), reference.points3D.size(), model.MeanReprojectionError(),
      reference_error, metres, result.rotation_error_deg.mean);
  EXPECT_GE(model.images.size(), reference.images.size());
  EXPECT_LE(model.MeanReprojectionError(), reference_error + 0.05);
  EXPECT_EQ(result.common_images, reference.images.size());
  EXPECT_LT(metres, 1.5);
  EXPECT_LT(result.rotation_error_deg.mean, 2.0);
}

INSTANTIATE_TEST_SUITE_P(Sets, MapperRealData,
                         ::testing::Values(RealSetCase{"brighton_beach", "gps_rotavg"},
                                           RealSetCase{"odm_test_data", "gps_rotavg"},
                                           RealSetCase{"testerarm", "gps_rotavg"},
                                           RealSetCase{"brighton_beach", "network"},
                                           RealSetCase{"odm_test_data", "network"},
                                           RealSetCase{"testerarm", "network"}),
                         [](const ::testing::TestParamInfo<RealSetCase>& info) {
                           return std::string(info.param.name) + "_" + info.param.pose_init;
                         });

// COLMAP's own figure for a model, from `colmap model_analyzer`.
double ColmapMeanReprojectionError(const std::string& model_dir) {
  const test::CommandResult result = test::RunCommand("colmap model_analyzer --path " + model_dir);
  std::smatch match;
  const std::regex pattern("Mean reprojection error: ([0-9.]+)px");
  if (result.exit_code != 0 || !std::regex_search(result.output, match, pattern)) return -1.0;
  return std::stod(match[1]);
}

TEST(GlobalRefinementRealDataTest, OdmReferenceDoesNotGetWorse) {
  DEEPAAT_REQUIRE_SHARED_DATA_SET(dataset, "odm_test_data");
  const std::string reference_dir = dataset + "/reference";
  Reconstruction model = ReadReconstruction(reference_dir);
  const double colmap_error = ColmapMeanReprojectionError(reference_dir);
  ASSERT_GT(colmap_error, 0.0) << "colmap model_analyzer failed on " << reference_dir;

  GlobalRefinementOptions options;
  const GlobalRefinementSummary summary =
      RefineGlobally(options, nullptr, nullptr, nullptr, &model);
  ASSERT_FALSE(summary.adjustments.empty());
  EXPECT_TRUE(summary.adjustments.back().success);
  std::cout << summary.adjustments.back().ToString() << "\n"
            << "COLMAP reference " << colmap_error << " px, after BA "
            << model.MeanReprojectionError() << " px, " << model.points3D.size() << " points"
            << std::endl;
  EXPECT_LE(model.MeanReprojectionError(), colmap_error);
  EXPECT_EQ(model.images.size(), ReadReconstruction(reference_dir).images.size());
}

}  // namespace
}  // namespace deepaat
