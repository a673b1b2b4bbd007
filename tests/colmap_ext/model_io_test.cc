// Sparse model I/O against the real colmap: our files vs `colmap
// model_converter`, and byte-identical write-back of a `colmap mapper` model.
#include "colmap_ext/model_io.h"

#include <gtest/gtest.h>

#include <random>

#include "colmap_ext/util/error.h"
#include "tests/test_util.h"

namespace deepaat {
namespace {

using test::ReadFileBytes;
using test::RunCommand;
using test::TempDir;

const char* const kModelFiles[] = {"cameras", "images", "points3D"};

// Cameras of every supported model, awkward numbers (tiny, huge, negative,
// integral) for the text formatting, unobserved keypoints and an empty track.
SparseModel MakeModel() {
  SparseModel model;
  const std::vector<std::pair<CameraModelId, std::vector<double>>> cameras = {
      {CameraModelId::kSimplePinhole, {1000, 400, 300}},
      {CameraModelId::kPinhole, {1000.5, 999.25, 400.125, 299.875}},
      {CameraModelId::kSimpleRadial, {457.14285714285717, 400, 225, -0.012345678901234567}},
      {CameraModelId::kRadial, {1100, 805.5, 598.25, -0.1, 1e-20}},
      {CameraModelId::kOpenCV, {1100, 1090, 805, 598, -0.1, 0.03, 0.001, -2.5e-7}},
  };
  for (size_t i = 0; i < cameras.size(); ++i) {
    Camera camera;
    camera.camera_id = static_cast<uint32_t>(i + 1);
    camera.model = cameras[i].first;
    camera.width = 800 + i;
    camera.height = 600;
    camera.params = cameras[i].second;
    model.cameras.push_back(camera);
  }
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> uniform(-1, 1);
  const int num_points = 40;
  for (uint32_t id = 1; id <= 6; ++id) {
    ModelImage image;
    image.image_id = id * 3;  // non-consecutive ids
    image.camera_id = 1 + (id % 5);
    image.name = "DJI_00" + std::to_string(10 + id) + ".JPG";
    image.qvec =
        Eigen::Vector4d(1, uniform(rng) * 0.1, uniform(rng) * 0.1, uniform(rng)).normalized();
    image.tvec = Eigen::Vector3d(uniform(rng) * 100, 1e-17 * id, -12345.678901234567);
    for (int p = 0; p < 30; ++p) {
      ModelPoint2D point;
      point.xy = Eigen::Vector2d(0.5 + p * 12.25, 1 / 3.0 + uniform(rng) * 300);
      if (p % 3 != 0) point.point3D_id = static_cast<uint64_t>((p * 7 + id) % num_points + 1);
      image.points2D.push_back(point);
    }
    model.images.push_back(image);
  }
  for (int p = 1; p <= num_points; ++p) {
    ModelPoint3D point;
    point.point3D_id = static_cast<uint64_t>(p);
    point.xyz = Eigen::Vector3d(uniform(rng) * 1e3, uniform(rng), p == 5 ? 1e300 : -2.0);
    point.rgb << static_cast<uint8_t>(p * 6), 0, 255;
    point.error = p == 7 ? -1.0 : std::abs(uniform(rng));
    if (p != 9) {  // point 9 keeps an empty track
      point.track.push_back({3, static_cast<uint32_t>(p % 30)});
      point.track.push_back({18, static_cast<uint32_t>((p * 5) % 30)});
    }
    model.points3D.push_back(point);
  }
  model.RebuildIndex();
  return model;
}

void ExpectSameModel(const SparseModel& a, const SparseModel& b) {
  ASSERT_EQ(a.cameras.size(), b.cameras.size());
  for (const Camera& camera : a.cameras) {
    const Camera* other = b.FindCamera(camera.camera_id);
    ASSERT_NE(other, nullptr);
    EXPECT_EQ(other->model, camera.model);
    EXPECT_EQ(other->width, camera.width);
    EXPECT_EQ(other->height, camera.height);
    EXPECT_EQ(other->params, camera.params);
  }
  ASSERT_EQ(a.images.size(), b.images.size());
  for (const ModelImage& image : a.images) {
    const ModelImage* other = b.FindImage(image.image_id);
    ASSERT_NE(other, nullptr);
    EXPECT_EQ(other->name, image.name);
    EXPECT_EQ(other->camera_id, image.camera_id);
    EXPECT_EQ(other->tvec, image.tvec);
    EXPECT_LT((other->qvec - image.qvec).norm(), 1e-15);  // colmap re-normalises
    ASSERT_EQ(other->points2D.size(), image.points2D.size());
    for (size_t i = 0; i < image.points2D.size(); ++i) {
      EXPECT_EQ(other->points2D[i].xy, image.points2D[i].xy);
      EXPECT_EQ(other->points2D[i].point3D_id, image.points2D[i].point3D_id);
    }
  }
  ASSERT_EQ(a.points3D.size(), b.points3D.size());
  for (const ModelPoint3D& point : a.points3D) {
    const ModelPoint3D* other = b.FindPoint3D(point.point3D_id);
    ASSERT_NE(other, nullptr);
    EXPECT_EQ(other->xyz, point.xyz);
    EXPECT_EQ(other->rgb, point.rgb);
    EXPECT_EQ(other->error, point.error);
    ASSERT_EQ(other->track.size(), point.track.size());
    for (size_t i = 0; i < point.track.size(); ++i) {
      EXPECT_EQ(other->track[i].image_id, point.track[i].image_id);
      EXPECT_EQ(other->track[i].point2D_idx, point.track[i].point2D_idx);
    }
  }
}

test::CommandResult ColmapConvert(const std::string& input, const std::string& output,
                                  const std::string& type) {
  std::filesystem::create_directories(output);
  return RunCommand("colmap model_converter --input_path " + input + " --output_path " + output +
                    " --output_type " + type);
}

void ExpectSameFiles(const std::string& dir_a, const std::string& dir_b, const std::string& ext) {
  for (const char* name : kModelFiles) {
    const std::string a = ReadFileBytes(dir_a + "/" + name + ext);
    const std::string b = ReadFileBytes(dir_b + "/" + name + ext);
    ASSERT_FALSE(a.empty()) << dir_a << "/" << name << ext;
    EXPECT_TRUE(a == b) << name << ext << " differs: " << dir_a << " vs " << dir_b;
  }
}

TEST(ModelIo, OurBinaryAndTextAgreeWithColmapModelConverter) {
  TempDir dir;
  const SparseModel model = MakeModel();
  std::filesystem::create_directories(dir / "ours_bin");
  WriteModel(model, dir / "ours_bin", ModelFormat::kBinary);

  // colmap reads our binary files ...
  const test::CommandResult to_txt = ColmapConvert(dir / "ours_bin", dir / "colmap_txt", "TXT");
  ASSERT_EQ(to_txt.exit_code, 0) << to_txt.output;
  const test::CommandResult to_bin = ColmapConvert(dir / "ours_bin", dir / "colmap_bin", "BIN");
  ASSERT_EQ(to_bin.exit_code, 0) << to_bin.output;
  // ... and keeps every value: our text reader sees what we wrote.
  ExpectSameModel(model, ReadModel(dir / "colmap_txt"));
  ExpectSameModel(model, ReadModel(dir / "colmap_bin"));

  // colmap writes in its hash-map order; given that same order (read back
  // from its binary), our text writer produces colmap's text byte for byte,
  // and our binary writer its binary.
  const SparseModel colmap_order = ReadModel(dir / "colmap_bin");
  std::filesystem::create_directories(dir / "ours_txt");
  WriteModel(colmap_order, dir / "ours_txt", ModelFormat::kText);
  ExpectSameFiles(dir / "ours_txt", dir / "colmap_txt", ".txt");
  std::filesystem::create_directories(dir / "ours_bin2");
  WriteModel(colmap_order, dir / "ours_bin2", ModelFormat::kBinary);
  ExpectSameFiles(dir / "ours_bin2", dir / "colmap_bin", ".bin");
}

TEST(ModelIo, ColmapMapperModelWritesBackByteIdentical) {
  DEEPAAT_REQUIRE_SHARED_DATA_SET(data_set, "odm_test_data");
  const std::string reference = data_set + "/reference";
  TempDir dir;
  const SparseModel model = ReadModel(reference);
  EXPECT_EQ(model.images.size(), 57u);
  EXPECT_GT(model.points3D.size(), 10000u);
  EXPECT_GT(model.MeanTrackLength(), 2.0);
  EXPECT_GT(model.MeanReprojectionError(), 0.1);
  EXPECT_LT(model.MeanReprojectionError(), 4.0);
  std::filesystem::create_directories(dir / "bin");
  WriteModel(model, dir / "bin", ModelFormat::kBinary);
  ExpectSameFiles(dir / "bin", reference, ".bin");

  // Text: colmap converts the reference; we read that and write it back.
  const test::CommandResult to_txt = ColmapConvert(reference, dir / "colmap_txt", "TXT");
  ASSERT_EQ(to_txt.exit_code, 0) << to_txt.output;
  const SparseModel text_model = ReadModel(dir / "colmap_txt");
  std::filesystem::create_directories(dir / "txt");
  WriteModel(text_model, dir / "txt", ModelFormat::kText);
  ExpectSameFiles(dir / "txt", dir / "colmap_txt", ".txt");
  // 17 significant digits: the text holds the exact doubles, so its binary
  // equals colmap's binary in the same (colmap's hash-map) order.
  const test::CommandResult to_bin = ColmapConvert(reference, dir / "colmap_bin", "BIN");
  ASSERT_EQ(to_bin.exit_code, 0) << to_bin.output;
  std::filesystem::create_directories(dir / "bin_from_txt");
  WriteModel(text_model, dir / "bin_from_txt", ModelFormat::kBinary);
  ExpectSameFiles(dir / "bin_from_txt", dir / "colmap_bin", ".bin");
}

TEST(ModelIo, ReadModelPrefersBinaryAndFallsBackToText) {
  TempDir dir;
  SparseModel model = MakeModel();
  std::filesystem::create_directories(dir / "m");
  WriteModel(model, dir / "m", ModelFormat::kText);
  ExpectSameModel(model, ReadModel(dir / "m"));
  // With both present, the binary wins.
  model.cameras[0].params[0] = 1234.5;
  WriteModel(model, dir / "m", ModelFormat::kBinary);
  EXPECT_EQ(ReadModel(dir / "m").FindCamera(1)->params[0], 1234.5);
  EXPECT_EQ(ParseModelFormat("BIN"), ModelFormat::kBinary);
  EXPECT_EQ(ParseModelFormat("txt"), ModelFormat::kText);
  EXPECT_THROW(ParseModelFormat("PLY"), Error);
}

TEST(ModelIo, WriteModelAtomicallyNeverOverwritesAndLeavesNoTemporaries) {
  TempDir dir;
  const SparseModel model = MakeModel();
  WriteModelAtomically(model, dir / "out/sparse", ModelFormat::kBinary);
  ExpectSameModel(model, ReadModel(dir / "out/sparse"));
  const std::string before = ReadFileBytes(dir / "out/sparse/images.bin");
  EXPECT_THROW(WriteModelAtomically(MakeModel(), dir / "out/sparse", ModelFormat::kText), Error);
  EXPECT_EQ(ReadFileBytes(dir / "out/sparse/images.bin"), before);
  EXPECT_FALSE(std::filesystem::exists(dir / "out/sparse/images.txt"));
  int entries = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir / "out")) {
    EXPECT_EQ(entry.path().filename(), "sparse");
    ++entries;
  }
  EXPECT_EQ(entries, 1);
}

TEST(SparseModel, PoseHelpersAndErrorsFollowColmapConventions) {
  SparseModel model = MakeModel();
  ModelImage& image = model.images[0];
  const Eigen::Matrix3d R =
      Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  const Eigen::Vector3d centre(10, -5, 120);
  image.SetPose(R, -R * centre);
  EXPECT_LT((image.Rotation() - R).norm(), 1e-12);
  EXPECT_LT((image.ProjectionCenter() - centre).norm(), 1e-9);

  // A point observed exactly at its projection has zero error; moving the
  // observation by (3, 4) px gives 5 px.
  model.RebuildIndex();
  ModelPoint3D& point = model.points3D[0];
  point.xyz = centre + R.transpose() * Eigen::Vector3d(1, 2, 50);
  point.track = {{image.image_id, 0}};
  const Camera& camera = *model.FindCamera(image.camera_id);
  image.points2D[0].xy = camera.CamToImage(Eigen::Vector2d(1, 2) / 50);
  model.UpdatePointErrors();
  EXPECT_LT(model.points3D[0].error, 1e-9);
  image.points2D[0].xy += Eigen::Vector2d(3, 4);
  model.UpdatePointErrors();
  EXPECT_NEAR(model.points3D[0].error, 5.0, 1e-9);
}

}  // namespace
}  // namespace deepaat
