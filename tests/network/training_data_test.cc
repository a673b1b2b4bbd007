// Cluster inputs and training blocks on a freshly simulated survey: GPS
// normalisation from GPS only, targets in the scene's ENU frame, labels
// from labels.txt or, without one, consistent with the simulator's truth, FLANN sampling.
#include "network/training_data.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>

#include "colmap_ext/database.h"
#include "colmap_ext/model_io.h"
#include "colmap_ext/util/error.h"
#include "mapper/io/observation_labels.h"
#include "tests/test_util.h"

namespace deepaat {
namespace {

namespace fs = std::filesystem;

// One small survey shared by the tests of this file (simulated once).
class NetworkDataTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new test::TempDir();
    const std::string command = test::DeepaatBinary() + " simulate --output_path " +
                                (*dir_ / "survey") +
                                " --num_images 36 --seed 4242 --write_plot 0"
                                " --Features.num_keypoints 800";
    const test::CommandResult result = test::RunCommand(command);
    ASSERT_EQ(result.exit_code, 0) << result.output;
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  static std::string Survey() { return *dir_ / "survey"; }
  static test::TempDir* dir_;
};
test::TempDir* NetworkDataTest::dir_ = nullptr;

TEST(NetworkGps, NormalizationIsMeanAndMaxDistance) {
  const std::vector<Eigen::Vector3d> gps = {{0, 0, 0}, {4, 0, 0}, {2, 3, 0}, {2, -3, 0}};
  const GpsNormalization g = ComputeGpsNormalization(gps);
  EXPECT_NEAR((g.centre - Eigen::Vector3d(2, 0, 0)).norm(), 0.0, 1e-12);
  EXPECT_NEAR(g.scale, 3.0, 1e-12);
  EXPECT_NEAR(g.Normalize(gps[2]).norm(), 1.0, 1e-12);
  EXPECT_NEAR((g.Denormalize(g.Normalize(gps[1])) - gps[1]).norm(), 0.0, 1e-12);
}

// A survey grid: nx strips of ny images, spacing in metres, at 100 m.
std::vector<Eigen::Vector3d> Grid(int nx, int ny, double spacing) {
  std::vector<Eigen::Vector3d> gps;
  for (int i = 0; i < nx; ++i) {
    for (int j = 0; j < ny; ++j)
      gps.emplace_back(i * spacing, j * spacing, 100 + 0.3 * ((i + j) % 3));
  }
  return gps;
}

// The normalisation as it was before it left gross outliers out.
GpsNormalization PlainMeanAndMaxDistance(const std::vector<Eigen::Vector3d>& gps) {
  GpsNormalization g;
  for (const Eigen::Vector3d& x : gps) g.centre += x;
  g.centre /= static_cast<double>(gps.size());
  g.scale = 0;
  for (const Eigen::Vector3d& x : gps) g.scale = std::max(g.scale, (x - g.centre).norm());
  return g;
}

TEST(NetworkGps, CleanClustersKeepTheMeanAndMaxDistance) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> uniform(-1, 1);
  std::vector<Eigen::Vector3d> disc;
  while (disc.size() < 120) {
    const Eigen::Vector2d p(uniform(rng), uniform(rng));
    if (p.norm() <= 1) disc.emplace_back(150 * p.x(), 150 * p.y(), 3 * uniform(rng));
  }
  for (const auto& gps :
       {Grid(10, 10, 20), Grid(1, 40, 15), Grid(2, 60, 25), Grid(12, 3, 30), disc}) {
    const GpsNormalization plain = PlainMeanAndMaxDistance(gps);
    const GpsNormalization g = ComputeGpsNormalization(gps);
    EXPECT_EQ(g.centre, plain.centre);
    EXPECT_EQ(g.scale, plain.scale);
  }
}

// One wrong fix (a multipath spike, 100-500 m) or an unsettled start (the
// first 4 images 150 m off), each pointing away from the block: the plain
// mean / max distance would squeeze the other cameras' inputs; the
// normalisation leaves the wrong fixes out. A fix wrong by less, within
// 2.5x the median distance, stays in (GPS alone cannot tell it from a
// camera at the cluster's edge); its drag on the scale is bounded by that
// (the start 100 m off: two of the four stay in, scale +51 %, plain +78 %).
TEST(NetworkGps, NormalizationIsNotDraggedByAGpsOutlier) {
  const std::vector<Eigen::Vector3d> clean = Grid(10, 10, 20);
  const GpsNormalization reference = ComputeGpsNormalization(clean);
  const Eigen::Vector3d away = (clean.front() - reference.centre).normalized();
  for (const double spike : {100.0, 500.0}) {
    std::vector<Eigen::Vector3d> gps = clean;
    gps.front() += spike * away;
    const GpsNormalization g = ComputeGpsNormalization(gps);
    const GpsNormalization plain = PlainMeanAndMaxDistance(gps);
    std::printf(
        "spike %.0f m: scale %.1f m (clean %.1f, plain %.1f), centre moved %.2f m "
        "(plain %.2f)\n",
        spike, g.scale, reference.scale, plain.scale, (g.centre - reference.centre).norm(),
        (plain.centre - reference.centre).norm());
    EXPECT_NEAR(g.scale, reference.scale, 0.02 * reference.scale);
    EXPECT_LT((g.centre - reference.centre).norm(), 0.015 * reference.scale);
    EXPECT_GT(plain.scale, 1.3 * reference.scale);  // what it guards against
    for (size_t i = 1; i < gps.size(); ++i) {
      ASSERT_LT((g.Normalize(gps[i]) - reference.Normalize(gps[i])).norm(), 0.03) << i;
    }
    EXPECT_GT(g.Normalize(gps.front()).norm(), 1.0);
  }
  for (const double offset : {100.0, 150.0}) {
    std::vector<Eigen::Vector3d> gps = clean;
    for (int i = 0; i < 4; ++i) gps[i] += offset * away;
    const GpsNormalization g = ComputeGpsNormalization(gps);
    const GpsNormalization plain = PlainMeanAndMaxDistance(gps);
    std::printf("start %.0f m off: scale %.1f m (clean %.1f, plain %.1f)\n", offset, g.scale,
                reference.scale, plain.scale);
    if (offset == 150.0) {
      EXPECT_NEAR(g.scale, reference.scale, 0.03 * reference.scale);
      // Leaving out four corner cameras moves the mean by 4/96 of their
      // ~110 m from it: 0.036 of the scale (the plain mean: 0.047).
      EXPECT_LT((g.centre - reference.centre).norm(), 0.04 * reference.scale);
    }
    EXPECT_LE(g.scale, plain.scale);
    EXPECT_LT(g.scale, 1.6 * reference.scale);  // 2.5x the median distance
  }
}

TEST_F(NetworkDataTest, TargetsAreInTheSceneEnuFrame) {
  const TrainingBlock block(Survey(), TrainingBlockOptions());
  ASSERT_TRUE(block.simulated());
  ASSERT_EQ(block.candidate_images().size(), 36u);
  // gps.txt holds true and GPS positions in the reference frame; the
  // distance between them must survive the change to the scene's frame.
  std::ifstream gps_file(Survey() + "/gps.txt");
  std::map<std::string, double> gps_error;
  std::string name;
  double te, tn, tu, ge, gn, gu;
  while (gps_file >> name >> te >> tn >> tu >> ge >> gn >> gu) {
    gps_error[name] = (Eigen::Vector3d(te, tn, tu) - Eigen::Vector3d(ge, gn, gu)).norm();
  }
  ASSERT_EQ(gps_error.size(), 36u);
  for (const uint32_t i : block.candidate_images()) {
    const SceneImage& image = block.scene().images[i];
    EXPECT_NEAR((block.TargetCenter(i) - image.gps_enu).norm(), gps_error.at(image.name), 0.05)
        << image.name;
    // Cameras look down: the optical axis (third row of R) points to -up.
    EXPECT_LT(block.TargetRotation(i).row(2).z(), -0.9);
  }
}

// labels.txt ("image_id keypoint_index inlier") as a map.
std::map<std::pair<uint32_t, uint32_t>, int> ReadLabelsFile(const std::string& path) {
  std::map<std::pair<uint32_t, uint32_t>, int> labels;
  for (const ObservationLabel& label : ReadObservationLabels(path)) {
    labels[{label.image_id, label.point2D_idx}] = label.inlier ? 1 : 0;
  }
  return labels;
}

// The block's label of every track observation against a labels map:
// {observations labelled in the map, of them agreeing, block outliers}.
struct LabelAgreement {
  size_t total = 0, agree = 0, outliers = 0;
};
LabelAgreement CompareLabels(const TrainingBlock& block,
                             const std::map<std::pair<uint32_t, uint32_t>, int>& truth) {
  LabelAgreement result;
  const Scene& scene = block.scene();
  for (size_t t = 0; t < scene.tracks.size(); ++t) {
    for (size_t k = 0; k < scene.tracks[t].observations.size(); ++k) {
      const TrackObservation& obs = scene.tracks[t].observations[k];
      const auto it = truth.find({scene.images[obs.image_index].image_id, obs.point2D_idx});
      if (it == truth.end()) continue;
      ++result.total;
      result.agree += (it->second != 0) == block.Label(t, k);
      result.outliers += !block.Label(t, k);
    }
  }
  return result;
}

// A copy of the survey without labels.txt: labels from the reference's
// tracks, as for a real block.
TEST_F(NetworkDataTest, ReferenceLabelsOfABlockWithoutLabelsFileMatchTheSimulator) {
  const std::string copy = *dir_ / "without_labels";
  fs::remove_all(copy);
  fs::copy(Survey(), copy, fs::copy_options::recursive);
  fs::remove(copy + "/labels.txt");
  const TrainingBlock block(copy, TrainingBlockOptions());
  const LabelAgreement labels = CompareLabels(block, ReadLabelsFile(Survey() + "/labels.txt"));
  std::printf("reference labels: %zu observations, %.2f%% agree with labels.txt, %.1f%% outliers\n",
              labels.total, 100.0 * labels.agree / labels.total,
              100.0 * labels.outliers / labels.total);
  ASSERT_GT(labels.total, 1000u);
  EXPECT_GT(static_cast<double>(labels.agree) / labels.total, 0.9);
  EXPECT_GT(labels.outliers, labels.total / 50);  // the survey has outliers, and they are found
}

// A rendered block's reference has cameras but no 3D points: its labels must
// come from labels.txt (once they silently came out all outliers), exactly,
// and a labels file that leaves observations out is refused.
TEST_F(NetworkDataTest, LabelsFileDecidesAndAReferenceWithoutPointsNeedsOne) {
  const std::string copy = *dir_ / "rendered_like";
  fs::remove_all(copy);
  fs::copy(Survey(), copy, fs::copy_options::recursive);
  SparseModel reference = ReadModel(copy + "/reference");
  reference.points3D.clear();
  for (ModelImage& image : reference.images) {
    for (ModelPoint2D& point : image.points2D) point.point3D_id = kInvalidPoint3DId;
  }
  WriteModel(reference, copy + "/reference", ModelFormat::kBinary);

  // Flip the first label in the file: the block follows it.
  std::map<std::pair<uint32_t, uint32_t>, int> truth = ReadLabelsFile(copy + "/labels.txt");
  truth.begin()->second = 1 - truth.begin()->second;
  {
    std::ofstream file(copy + "/labels.txt");
    for (const auto& [key, inlier] : truth)
      file << key.first << " " << key.second << " " << inlier << "\n";
  }
  const LabelAgreement labels = CompareLabels(TrainingBlock(copy, TrainingBlockOptions()), truth);
  ASSERT_GT(labels.total, 1000u);
  EXPECT_EQ(labels.agree, labels.total);
  EXPECT_LT(labels.outliers, labels.total / 2);

  // Without the file: an error naming it, not a block of outliers.
  fs::rename(copy + "/labels.txt", copy + "/labels.full");
  try {
    TrainingBlock block(copy, TrainingBlockOptions());
    FAIL() << "a reference without points and no labels.txt was accepted";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find("labels.txt"), std::string::npos) << error.what();
  }
  // A file that leaves out observations: an error naming the file.
  {
    std::ifstream full(copy + "/labels.full");
    std::ofstream half(copy + "/labels.txt");
    std::string line;
    for (int n = 0; std::getline(full, line); ++n) {
      if (n % 2 == 0) half << line << "\n";
    }
  }
  try {
    TrainingBlock block(copy, TrainingBlockOptions());
    FAIL() << "a labels file missing observations was accepted";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find("labels.txt: no label for"), std::string::npos)
        << error.what();
  }
}

TEST_F(NetworkDataTest, InputsDependOnGpsOnlyNotOnReferencePoses) {
  const TrainingBlock block(Survey(), TrainingBlockOptions());
  // A copy of the survey whose reference poses are moved by metres.
  const std::string moved = *dir_ / "moved";
  fs::create_directories(moved + "/reference");
  fs::copy_file(Survey() + "/database.db", moved + "/database.db");
  fs::copy_file(Survey() + "/reference/origin.txt", moved + "/reference/origin.txt");
  SparseModel reference = ReadModel(Survey() + "/reference");
  for (ModelImage& image : reference.images) image.tvec += Eigen::Vector3d(7.0, -3.0, 5.0);
  WriteModel(reference, moved + "/reference", ModelFormat::kBinary);
  const TrainingBlock moved_block(moved, TrainingBlockOptions());

  std::vector<uint32_t> images = block.NearestByGps(block.candidate_images()[5], 20);
  ASSERT_EQ(images.size(), 20u);
  const ClusterInput a = BuildClusterInput(block.scene(), images);
  const ClusterInput b = BuildClusterInput(moved_block.scene(), images);
  EXPECT_EQ(a.measurements, b.measurements);
  EXPECT_EQ(a.CopyDescriptors(), b.CopyDescriptors());
  EXPECT_EQ(a.gps_normalization.centre, b.gps_normalization.centre);
  EXPECT_EQ(a.gps_normalization.scale, b.gps_normalization.scale);
  const TrainingSample sa = MakeSample(block, a);
  const TrainingSample sb = MakeSample(moved_block, b);
  EXPECT_GT((sa.target_offsets - sb.target_offsets).abs().max().item<float>(), 1e-3);

  // The GPS normalisation is the mean / max distance of the cluster's GPS.
  EXPECT_EQ(a.gps_normalization.centre, ComputeGpsNormalization(a.gps_enu).centre);
  for (size_t m = 0; m < images.size(); ++m) {
    EXPECT_EQ(a.gps_enu[m], block.scene().images[images[m]].gps_enu);
  }
}

TEST_F(NetworkDataTest, SamplesAreGpsNeighbourhoodsWithConsistentTracks) {
  const TrainingBlock block(Survey(), TrainingBlockOptions());
  SampleOptions options;
  options.min_images = 12;
  options.max_images = 16;
  std::mt19937_64 rng(3);
  const TrainingSample sample = DrawSample(block, options, &rng);
  const ClusterInput& input = sample.input;
  ASSERT_GE(input.NumCameras(), 2u);
  ASSERT_LE(input.NumCameras(), 16u);
  // Every observation maps back to its scene track; tracks have >= 2 views.
  std::vector<int> views(input.NumPoints(), 0);
  for (size_t i = 0; i < input.NumObservations(); ++i) {
    const ClusterObservation& obs = input.observations[i];
    ++views[obs.point];
    EXPECT_EQ(input.track_indices[obs.point], obs.track_index);
    const TrackObservation& track_obs =
        block.scene().tracks[obs.track_index].observations[obs.observation_index];
    EXPECT_EQ(track_obs.image_index, input.image_indices[obs.camera]);
    EXPECT_EQ(sample.labels[i].item<float>(), block.Label(obs.track_index, obs.observation_index));
    if (i > 0) {
      EXPECT_LE(input.observations[i - 1].camera, obs.camera);
    }
  }
  for (const int v : views) EXPECT_GE(v, 2);
  // Each observation's descriptor (a row of the scene's table, not a copy)
  // is its keypoint's in the database.
  const Database database(Survey() + "/database.db");
  std::map<uint32_t, FeatureDescriptors> descriptors_of;
  for (size_t i = 0; i < input.NumObservations(); ++i) {
    const ClusterObservation& obs = input.observations[i];
    const TrackObservation& track_obs =
        block.scene().tracks[obs.track_index].observations[obs.observation_index];
    const uint32_t image_id = block.scene().images[track_obs.image_index].image_id;
    if (!descriptors_of.count(image_id))
      descriptors_of[image_id] = database.ReadDescriptors(image_id);
    const FeatureDescriptors& image_descriptors = descriptors_of[image_id];
    ASSERT_TRUE(std::equal(input.Descriptor(i), input.Descriptor(i) + 128,
                           image_descriptors.row(track_obs.point2D_idx).data()))
        << "observation " << i;
  }
  // FLANN neighbours are the true nearest by GPS distance.
  const uint32_t centre = block.candidate_images()[0];
  const std::vector<uint32_t> nearest = block.NearestByGps(centre, 8);
  ASSERT_EQ(nearest.size(), 8u);
  EXPECT_EQ(nearest[0], centre);
  double farthest = 0;
  for (const uint32_t i : nearest) {
    farthest = std::max(
        farthest, (block.scene().images[i].gps_enu - block.scene().images[centre].gps_enu).norm());
  }
  for (const uint32_t i : block.candidate_images()) {
    if (std::find(nearest.begin(), nearest.end(), i) != nearest.end()) continue;
    EXPECT_GE((block.scene().images[i].gps_enu - block.scene().images[centre].gps_enu).norm(),
              farthest - 1e-6);
  }
}

// A cluster that shares no track would give an empty BCE mean (NaN) and
// poison every weight in one step: DrawSample draws again, and names the
// block when no draw has a track (a single image never shares one).
TEST_F(NetworkDataTest, ClustersSharingNoTrackAreNeverSamples) {
  const TrainingBlock block(Survey(), TrainingBlockOptions());
  SampleOptions options;
  options.min_images = 1;
  options.max_images = 1;
  std::mt19937_64 rng(3);
  try {
    DrawSample(block, options, &rng);
    FAIL() << "a one-image sample was drawn";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find(block.dir()), std::string::npos) << error.what();
    EXPECT_NE(std::string(error.what()).find("share no track"), std::string::npos) << error.what();
  }
  // One or two images: the two-image draws are kept, never an empty one.
  options.max_images = 2;
  for (int i = 0; i < 20; ++i) {
    const TrainingSample sample = DrawSample(block, options, &rng);
    EXPECT_EQ(sample.input.NumCameras(), 2u);
    EXPECT_GT(sample.input.NumObservations(), 0u);
  }
}

// A turned sample is the same block seen in a world turned about the
// vertical: every camera sees every other camera's target centre in the
// same direction, GPS-to-target offsets keep their length, and the images
// (measurements, labels) are untouched; the GPS normalisation turns with it.
TEST_F(NetworkDataTest, TurnedSamplesAreTheSameGeometryInATurnedWorld) {
  const TrainingBlock block(Survey(), TrainingBlockOptions());
  SampleOptions options;
  options.min_images = options.max_images = 12;
  options.augment = false;
  std::mt19937_64 rng(5);
  const TrainingSample original = DrawSample(block, options, &rng);
  TrainingSample turned = original;
  turned.target_quats = original.target_quats.clone();
  turned.target_offsets = original.target_offsets.clone();
  const double yaw = 2.0;
  TurnAboutVertical(yaw, &turned);

  EXPECT_EQ(turned.input.measurements, original.input.measurements);
  EXPECT_TRUE(torch::equal(turned.labels, original.labels));
  EXPECT_NEAR(turned.input.gps_normalization.scale, original.input.gps_normalization.scale, 1e-9);
  const auto rotation = [](const TrainingSample& s, size_t j) {
    const float* q = s.target_quats.data_ptr<float>() + 4 * j;
    return Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized().toRotationMatrix();
  };
  const size_t m = original.input.NumCameras();
  ASSERT_EQ(m, 12u);
  double largest_turn = 0;
  for (size_t j = 0; j < m; ++j) {
    const Eigen::Vector3d gps_move = turned.input.gps_enu[j] - original.input.gps_enu[j];
    largest_turn = std::max(largest_turn, gps_move.norm());
    EXPECT_NEAR(gps_move.z(), 0.0, 1e-9);
    for (size_t k = 0; k < m; ++k) {
      const Eigen::Vector3d before =
          rotation(original, j) * (original.target_centers[k] - original.target_centers[j]);
      const Eigen::Vector3d after =
          rotation(turned, j) * (turned.target_centers[k] - turned.target_centers[j]);
      EXPECT_LT((after - before).norm(), 1e-5 * (1.0 + before.norm())) << j << " " << k;
    }
    const auto offset = [](const TrainingSample& s, size_t j) {
      const float* d = s.target_offsets.data_ptr<float>() + 3 * j;
      return Eigen::Vector3d(d[0], d[1], d[2]);
    };
    EXPECT_NEAR(offset(turned, j).norm(), offset(original, j).norm(), 1e-5);
  }
  EXPECT_GT(largest_turn, 1.0);  // the world did turn (metres)
  // A full turn back gives the original GPS.
  TurnAboutVertical(-yaw, &turned);
  for (size_t j = 0; j < m; ++j) {
    EXPECT_LT((turned.input.gps_enu[j] - original.input.gps_enu[j]).norm(), 1e-6);
  }
}

}  // namespace
}  // namespace deepaat
