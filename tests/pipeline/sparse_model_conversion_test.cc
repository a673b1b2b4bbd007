// Reconstruction <-> SparseModel at the file edge: a `colmap mapper` model
// read, converted to the mapper's Reconstruction and back, writes the same
// bytes.
#include "mapper/io/sparse_model_conversion.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "colmap_ext/model_io.h"
#include "tests/test_util.h"

namespace deepaat {
namespace {

using test::ReadFileBytes;
using test::TempDir;

TEST(SparseModelConversion, AColmapModelRoundTripsByteIdentical) {
  DEEPAAT_REQUIRE_SHARED_DATA_SET(data_set, "odm_test_data");
  const std::string reference = data_set + "/reference";
  const SparseModel model = ReadModel(reference);
  const Reconstruction reconstruction = FromSparseModel(model);
  ASSERT_EQ(reconstruction.images.size(), model.images.size());
  ASSERT_EQ(reconstruction.points3D.size(), model.points3D.size());
  EXPECT_EQ(reconstruction.NumObservations(), model.NumObservations());
  EXPECT_EQ(reconstruction.MeanReprojectionError(), model.MeanReprojectionError());
  for (const ModelImage& image : model.images) {
    const Image* converted = reconstruction.FindImage(image.image_id);
    ASSERT_NE(converted, nullptr);
    EXPECT_EQ(converted->name, image.name);
    EXPECT_EQ(converted->Rotation(), image.Rotation());
    EXPECT_EQ(converted->ProjectionCenter(), image.ProjectionCenter());
  }

  TempDir dir;
  for (const ModelFormat format : {ModelFormat::kBinary, ModelFormat::kText}) {
    const std::string ext = format == ModelFormat::kBinary ? ".bin" : ".txt";
    const std::string direct = dir / ("direct" + ext), converted = dir / ("converted" + ext);
    std::filesystem::create_directories(direct);
    std::filesystem::create_directories(converted);
    WriteModel(model, direct, format);
    WriteModel(ToSparseModel(reconstruction), converted, format);
    for (const char* name : {"cameras", "images", "points3D"}) {
      const std::string expected = ReadFileBytes(direct + "/" + name + ext);
      ASSERT_FALSE(expected.empty()) << name << ext;
      EXPECT_TRUE(ReadFileBytes(converted + "/" + name + ext) == expected) << name << ext;
      if (format == ModelFormat::kBinary) {
        EXPECT_TRUE(expected == ReadFileBytes(reference + "/" + name + ext)) << name << ext;
      }
    }
  }
}

// Errors recomputed on the Reconstruction are the file model's.
TEST(SparseModelConversion, PointErrorsAreRecomputedAsOnTheFileModel) {
  DEEPAAT_REQUIRE_SHARED_DATA_SET(data_set, "odm_test_data");
  SparseModel model = ReadModel(data_set + "/reference");
  Reconstruction reconstruction = FromSparseModel(model);
  model.UpdatePointErrors();
  reconstruction.UpdatePointErrors();
  ASSERT_EQ(reconstruction.points3D.size(), model.points3D.size());
  for (size_t i = 0; i < model.points3D.size(); ++i) {
    EXPECT_EQ(reconstruction.points3D[i].error, model.points3D[i].error) << i;
  }
}

}  // namespace
}  // namespace deepaat
