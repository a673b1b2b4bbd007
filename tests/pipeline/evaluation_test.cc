#include "mapper/pipeline/evaluation.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <fstream>
#include <nlohmann/json.hpp>

#include "mapper/io/sparse_model_conversion.h"
#include "tests/sfm/synthetic_scene.h"
#include "tests/test_util.h"

namespace deepaat {
namespace {

Reconstruction SmallModel() {
  test::SyntheticSceneOptions options;
  options.num_points = 300;
  return test::MakeSyntheticScene(options).ground_truth;
}

TEST(EvaluationTest, ModelAgainstItselfHasZeroError) {
  const Reconstruction model = SmallModel();
  for (const bool align : {false, true}) {
    EvaluationOptions options;
    options.align = align;
    const EvaluationResult result = Evaluate(model, model, options);
    EXPECT_EQ(result.registered, model.images.size());
    EXPECT_EQ(result.reference_registered, model.images.size());
    EXPECT_EQ(result.common_images, model.images.size());
    EXPECT_EQ(result.points, model.points3D.size());
    EXPECT_NEAR(result.mean_reprojection_error_px, model.MeanReprojectionError(), 1e-9);
    EXPECT_LT(result.position_error_m.max, 1e-9);
    EXPECT_LT(result.rotation_error_deg.max, 1e-6);
    EXPECT_EQ(result.per_image.size(), model.images.size());
  }
}

TEST(EvaluationTest, ReportsTheErrorOfAKnownTransform) {
  const Reconstruction reference = SmallModel();
  Reconstruction model = reference;
  // Shift every camera by 2 m east and rotate it by 0.5 degrees about its
  // own optical axis: not a similarity of the whole block if done per image
  // in alternating directions.
  for (size_t i = 0; i < model.images.size(); ++i) {
    Image& image = model.images[i];
    const double sign = i % 2 == 0 ? 1.0 : -1.0;
    const Eigen::Vector3d center = image.ProjectionCenter() + Eigen::Vector3d(sign * 2.0, 0, 0);
    const Eigen::Matrix3d R =
        Eigen::AngleAxisd(sign * 0.5 * M_PI / 180.0, Eigen::Vector3d::UnitZ()).matrix() *
        image.Rotation();
    image.SetPose(R, -R * center);
  }
  EvaluationOptions options;
  options.align = false;
  const EvaluationResult result = Evaluate(model, reference, options);
  EXPECT_NEAR(result.position_error_m.mean, 2.0, 1e-9);
  EXPECT_NEAR(result.position_error_m.median, 2.0, 1e-9);
  EXPECT_NEAR(result.position_error_m.max, 2.0, 1e-9);
  EXPECT_NEAR(result.rotation_error_deg.mean, 0.5, 1e-9);

  // A whole-model sim3 vanishes after alignment, and is the error without.
  Reconstruction moved = reference;
  Sim3 sim3;
  sim3.scale = 1.0;
  sim3.t = Eigen::Vector3d(3, 4, 0);  // 5 m
  TransformModel(sim3, &moved);
  const EvaluationResult direct = Evaluate(moved, reference, options);
  EXPECT_NEAR(direct.position_error_m.median, 5.0, 1e-9);
  options.align = true;
  const EvaluationResult aligned = Evaluate(moved, reference, options);
  EXPECT_TRUE(aligned.aligned);
  EXPECT_LT(aligned.position_error_m.max, 1e-9);
  EXPECT_LT((aligned.model_to_reference.t + sim3.t).norm(), 1e-9);
}

TEST(EvaluationTest, ClassifiesInlierDecisions) {
  const Reconstruction model = SmallModel();
  const Image& image = model.images[0];
  size_t tracked = 0, untracked = 0;
  while (image.points2D[tracked].point3D_id == kInvalidPoint3DId) ++tracked;
  while (image.points2D[untracked].point3D_id != kInvalidPoint3DId) ++untracked;
  std::vector<ObservationLabel> labels = {
      {image.image_id, static_cast<uint32_t>(tracked), true},     // TP
      {image.image_id, static_cast<uint32_t>(tracked), false},    // FP
      {image.image_id, static_cast<uint32_t>(untracked), false},  // TN
      {image.image_id, static_cast<uint32_t>(untracked), true},   // FN
      {image.image_id, static_cast<uint32_t>(untracked), false},  // TN
      {9999, 0, true},                                            // FN: not registered
      {image.image_id, 1000000, true},                            // no such keypoint
  };
  const InlierClassification c = ClassifyInliers(model, labels);
  EXPECT_EQ(c.num_labels, 6u);
  EXPECT_EQ(c.num_unmatched_labels, 1u);
  EXPECT_EQ(c.true_positives, 1u);
  EXPECT_EQ(c.false_positives, 1u);
  EXPECT_EQ(c.true_negatives, 2u);
  EXPECT_EQ(c.false_negatives, 2u);
  EXPECT_NEAR(c.accuracy, 3.0 / 6.0, 1e-12);
  EXPECT_NEAR(c.precision, 0.5, 1e-12);
  EXPECT_NEAR(c.recall, 1.0 / 3.0, 1e-12);
  EXPECT_NEAR(c.f1, 2 * 0.5 / 3.0 / (0.5 + 1.0 / 3.0), 1e-12);
}

TEST(EvaluationTest, ReadsLabelFiles) {
  test::TempDir dir;
  {
    std::ofstream file(dir / "labels.txt");
    file << "# image_id keypoint_index inlier\n3 17 1\n\n4 0 0\n";
  }
  const std::vector<ObservationLabel> labels = ReadObservationLabels(dir / "labels.txt");
  ASSERT_EQ(labels.size(), 2u);
  EXPECT_EQ(labels[0].image_id, 3u);
  EXPECT_EQ(labels[0].point2D_idx, 17u);
  EXPECT_TRUE(labels[0].inlier);
  EXPECT_FALSE(labels[1].inlier);
  {
    std::ofstream file(dir / "bad.txt");
    file << "3 17 2\n";
  }
  try {
    ReadObservationLabels(dir / "bad.txt");
    FAIL() << "no error";
  } catch (const std::exception& error) {
    EXPECT_NE(std::string(error.what()).find("bad.txt:1"), std::string::npos) << error.what();
  }
}

TEST(EvaluationTest, JsonHasTheFixedKeys) {
  const Reconstruction model = SmallModel();
  const std::vector<ObservationLabel> labels = {{model.images[0].image_id, 0, true}};
  const nlohmann::json json =
      nlohmann::json::parse(EvaluationToJson(Evaluate(model, model, EvaluationOptions(), &labels)));
  for (const char* key : {"registered", "reference_registered", "common_images", "points",
                          "mean_reprojection_error_px"}) {
    EXPECT_TRUE(json.contains(key)) << key;
  }
  for (const char* key : {"position_error_m", "rotation_error_deg"}) {
    for (const char* stat : {"mean", "median", "max"}) EXPECT_TRUE(json[key].contains(stat));
  }
  for (const char* key : {"accuracy", "precision", "recall", "f1"}) {
    EXPECT_TRUE(json["outliers"].contains(key)) << key;
  }
  EXPECT_EQ(json["registered"], model.images.size());
}

TEST(EvaluateCommandTest, ModelAgainstItselfAndAShiftedCopy) {
  test::TempDir dir;
  const Reconstruction model = SmallModel();
  WriteModel(ToSparseModel(model), dir.path().string(), ModelFormat::kBinary);
  const std::string binary = test::DeepaatBinary();
  test::CommandResult result =
      test::RunCommand(binary + " evaluate --model_path " + dir.path().string() +
                       " --reference_path " + dir.path().string() + " --json");
  ASSERT_EQ(result.exit_code, 0) << result.output;
  const nlohmann::json json = nlohmann::json::parse(result.output);
  EXPECT_EQ(json["common_images"], model.images.size());
  EXPECT_LT(json["position_error_m"]["max"].get<double>(), 1e-9);

  // Shifted by 5 m: 5 m unaligned, 0 aligned; the table by default.
  Reconstruction moved = model;
  Sim3 sim3;
  sim3.t = Eigen::Vector3d(0, 3, 4);
  TransformModel(sim3, &moved);
  std::filesystem::create_directories(dir.path() / "moved");
  WriteModel(ToSparseModel(moved), (dir.path() / "moved").string(), ModelFormat::kText);
  result = test::RunCommand(binary + " evaluate --model_path " + (dir / "moved") +
                            " --reference_path " + dir.path().string() + " --align 0 --json");
  ASSERT_EQ(result.exit_code, 0) << result.output;
  EXPECT_NEAR(nlohmann::json::parse(result.output)["position_error_m"]["median"].get<double>(), 5.0,
              1e-6);
  result = test::RunCommand(binary + " evaluate --model_path " + (dir / "moved") +
                            " --reference_path " + dir.path().string());
  ASSERT_EQ(result.exit_code, 0) << result.output;
  EXPECT_NE(result.output.find("Position error [m]"), std::string::npos) << result.output;

  result = test::RunCommand(binary + " evaluate --model_path " + (dir / "missing") +
                            " --reference_path " + dir.path().string());
  EXPECT_EQ(result.exit_code, 1);
  EXPECT_NE(result.output.find("error: "), std::string::npos) << result.output;
}

}  // namespace
}  // namespace deepaat
