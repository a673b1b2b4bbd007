#include "network/training_data.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <filesystem>
#include <flann/flann.hpp>
#include <functional>
#include <numeric>
#include <unordered_map>

#include "colmap_ext/database.h"
#include "colmap_ext/geometry/sim3.h"
#include "colmap_ext/model_io.h"
#include "colmap_ext/util/error.h"
#include "mapper/io/observation_labels.h"
#include "mapper/scene/enu_frame.h"
#include "mapper/scene/scene_loader.h"

namespace deepaat {

struct TrainingBlock::GpsIndex {
  std::vector<float> data;  // [candidates x 3]
  std::unique_ptr<flann::Index<flann::L2<float>>> index;
};

namespace {

// Reference poses expressed in the scene's ENU frame.
struct ReferenceInScene {
  Eigen::Matrix3d rotation_change = Eigen::Matrix3d::Identity();  // R_scene = R_ref * this
  std::function<Eigen::Vector3d(const Eigen::Vector3d&)> center;
};

// Simulated block: exact change of tangent plane (ref ENU -> WGS84 -> scene ENU).
ReferenceInScene FromEnuOrigin(const EnuFrame& reference, const EnuFrame& scene) {
  ReferenceInScene out;
  out.rotation_change = reference.EnuToEcefRotation().transpose() * scene.EnuToEcefRotation();
  out.center = [reference, scene](const Eigen::Vector3d& c) {
    return scene.Wgs84ToEnu(reference.EnuToWgs84(c));
  };
  return out;
}

// Real block: similarity (Umeyama) from reference centres to GPS ENU.
ReferenceInScene FromGpsAlignment(const Scene& scene,
                                  const std::vector<const ModelImage*>& reference_of,
                                  const std::string& dir) {
  std::vector<Eigen::Vector3d> reference_centers, gps;
  for (size_t i = 0; i < scene.images.size(); ++i) {
    if (reference_of[i] != nullptr && scene.images[i].has_gps) {
      reference_centers.push_back(reference_of[i]->ProjectionCenter());
      gps.push_back(scene.images[i].gps_enu);
    }
  }
  if (reference_centers.size() < 3) {
    throw Error(dir + ": fewer than 3 reference images with GPS, cannot align to GPS");
  }
  Eigen::Matrix3Xd src(3, reference_centers.size()), dst(3, gps.size());
  for (size_t i = 0; i < gps.size(); ++i) {
    src.col(i) = reference_centers[i];
    dst.col(i) = gps[i];
  }
  Sim3 sim;
  if (!EstimateSim3Umeyama(src, dst, &sim)) {
    throw Error(dir + ": the reference centres (on one line?) cannot be aligned to the GPS");
  }
  ReferenceInScene out;
  out.rotation_change = sim.R.transpose();  // R' = R_ref R_s^T
  out.center = [sim](const Eigen::Vector3d& c) { return sim.Apply(c); };
  return out;
}

bool Reprojects(const SparseModel& model, const ModelImage& image, const Eigen::Vector3d& xyz,
                const Eigen::Vector2d& keypoint, double max_error) {
  const Camera* camera = model.FindCamera(image.camera_id);
  Eigen::Vector2d projected;
  return camera != nullptr &&
         camera->ProjectToImage(image.Rotation() * xyz + image.tvec, &projected) &&
         (projected - keypoint).norm() <= max_error;
}

// The reference point most of a track's keypoints belong to (ties: the
// smaller id; kInvalidPoint3DId if none); `point_ids` gets each
// observation's reference point.
uint64_t MajorityReferencePoint(const std::vector<TrackObservation>& observations,
                                const std::vector<const ModelImage*>& reference_of,
                                std::vector<uint64_t>* point_ids) {
  point_ids->assign(observations.size(), kInvalidPoint3DId);
  std::unordered_map<uint64_t, int> votes;
  for (size_t k = 0; k < observations.size(); ++k) {
    const ModelImage* image = reference_of[observations[k].image_index];
    if (image == nullptr || observations[k].point2D_idx >= image->points2D.size()) continue;
    (*point_ids)[k] = image->points2D[observations[k].point2D_idx].point3D_id;
    if ((*point_ids)[k] != kInvalidPoint3DId) ++votes[(*point_ids)[k]];
  }
  uint64_t majority = kInvalidPoint3DId;
  int best = 0;
  for (const auto& [id, count] : votes) {
    if (count > best || (count == best && id < majority)) {
      best = count;
      majority = id;
    }
  }
  return majority;
}

// Labels of one track's observations (1: inlier): an observation is an
// inlier if its keypoint belongs to the track's majority reference point,
// or reprojects from that point within max_error. A track without one
// stays all 0.
void LabelTrack(const Scene& scene, const SparseModel& reference,
                const std::vector<const ModelImage*>& reference_of,
                const std::vector<TrackObservation>& observations, double max_error,
                uint8_t* labels) {
  std::vector<uint64_t> point_ids;
  const uint64_t majority = MajorityReferencePoint(observations, reference_of, &point_ids);
  if (majority == kInvalidPoint3DId) return;
  const ModelPoint3D* point = reference.FindPoint3D(majority);
  for (size_t k = 0; k < observations.size(); ++k) {
    bool inlier = point_ids[k] == majority;
    const ModelImage* image = reference_of[observations[k].image_index];
    if (!inlier && point != nullptr && image != nullptr) {
      const SceneImage& scene_image = scene.images[observations[k].image_index];
      inlier = Reprojects(reference, *image, point->xyz,
                          scene_image.keypoints[observations[k].point2D_idx], max_error);
    }
    labels[k] = inlier ? 1 : 0;
  }
}

// Labels of every track observation from a block's labels.txt (the
// simulator's or `deepaat label`'s exact labels). Throws if it leaves one
// unlabelled: a stale file must not silently turn observations into outliers.
void LabelFromFile(const Scene& scene, const std::string& path,
                   const std::vector<size_t>& track_offsets, std::vector<uint8_t>* labels) {
  const auto key = [](uint32_t image_id, uint32_t point2D_idx) {
    return (uint64_t{image_id} << 32) | point2D_idx;
  };
  std::unordered_map<uint64_t, bool> inlier_of;
  for (const ObservationLabel& label : ReadObservationLabels(path)) {
    inlier_of[key(label.image_id, label.point2D_idx)] = label.inlier;
  }
  size_t num_missing = 0;
  for (size_t t = 0; t < scene.tracks.size(); ++t) {
    const std::vector<TrackObservation>& observations = scene.tracks[t].observations;
    for (size_t k = 0; k < observations.size(); ++k) {
      const TrackObservation& obs = observations[k];
      const auto found =
          inlier_of.find(key(scene.images[obs.image_index].image_id, obs.point2D_idx));
      num_missing += found == inlier_of.end();
      (*labels)[track_offsets[t] + k] = found != inlier_of.end() && found->second ? 1 : 0;
    }
  }
  if (num_missing > 0) {
    throw Error(path + ": no label for " + std::to_string(num_missing) + " of " +
                std::to_string(labels->size()) + " track observations of the database");
  }
}

}  // namespace

TrainingBlock::TrainingBlock(const std::string& dir, const TrainingBlockOptions& options)
    : dir_(dir) {
  const std::string database_path = dir + "/database.db";
  const std::string reference_dir = dir + "/reference";
  if (!std::filesystem::exists(database_path)) throw Error(dir + ": no database.db");
  if (!std::filesystem::is_directory(reference_dir)) throw Error(dir + ": no reference/ model");
  {
    const Database database(database_path);
    SceneLoaderOptions loader_options;
    loader_options.min_num_matches = options.min_num_matches;
    loader_options.load_descriptors = true;
    scene_ = LoadScene(database, loader_options);
  }
  SparseModel reference = ReadModel(reference_dir);
  reference.RebuildIndex();

  // Images in both, and the frame change of the reference.
  std::vector<const ModelImage*> reference_of(scene_.images.size(), nullptr);
  for (size_t i = 0; i < scene_.images.size(); ++i) {
    reference_of[i] = reference.FindImageByName(scene_.images[i].name);
  }
  const std::string origin_path = reference_dir + "/origin.txt";
  simulated_ = std::filesystem::exists(origin_path);
  const ReferenceInScene frame = simulated_
                                     ? FromEnuOrigin(EnuFrame::Read(origin_path), scene_.enu_frame)
                                     : FromGpsAlignment(scene_, reference_of, dir);
  rotations_.assign(scene_.images.size(), Eigen::Matrix3d::Identity());
  centers_.assign(scene_.images.size(), Eigen::Vector3d::Zero());
  for (size_t i = 0; i < scene_.images.size(); ++i) {
    if (reference_of[i] == nullptr || !scene_.images[i].has_gps) continue;
    rotations_[i] = reference_of[i]->Rotation() * frame.rotation_change;
    centers_[i] = frame.center(reference_of[i]->ProjectionCenter());
    candidates_.push_back(static_cast<uint32_t>(i));
  }
  if (candidates_.size() < 3)
    throw Error(dir + ": fewer than 3 images in both database and reference");

  track_offsets_.resize(scene_.tracks.size() + 1, 0);
  for (size_t t = 0; t < scene_.tracks.size(); ++t) {
    track_offsets_[t + 1] = track_offsets_[t] + scene_.tracks[t].observations.size();
  }
  labels_.assign(track_offsets_.back(), 0);
  const std::string labels_path = dir + "/labels.txt";
  if (std::filesystem::exists(labels_path)) {
    LabelFromFile(scene_, labels_path, track_offsets_, &labels_);
  } else {
    for (size_t t = 0; t < scene_.tracks.size(); ++t) {
      LabelTrack(scene_, reference, reference_of, scene_.tracks[t].observations,
                 options.max_reprojection_error, &labels_[track_offsets_[t]]);
    }
  }
  if (std::find(labels_.begin(), labels_.end(), 1) == labels_.end()) {
    throw Error(dir +
                ": no track observation is an inlier (a reference without 3D points "
                "needs the block's labels.txt)");
  }

  gps_index_ = std::make_unique<GpsIndex>();
  for (const uint32_t i : candidates_) {
    for (int c = 0; c < 3; ++c)
      gps_index_->data.push_back(static_cast<float>(scene_.images[i].gps_enu[c]));
  }
  const flann::Matrix<float> points(gps_index_->data.data(), candidates_.size(), 3);
  gps_index_->index =
      std::make_unique<flann::Index<flann::L2<float>>>(points, flann::KDTreeSingleIndexParams(8));
  gps_index_->index->buildIndex();
}

TrainingBlock::~TrainingBlock() = default;

double TrainingBlock::InlierFraction() const {
  if (labels_.empty()) return 0.0;
  size_t inliers = 0;
  for (const uint8_t label : labels_) inliers += label;
  return static_cast<double>(inliers) / static_cast<double>(labels_.size());
}

std::vector<uint32_t> TrainingBlock::NearestByGps(uint32_t centre, size_t k) const {
  k = std::min(k, candidates_.size());
  float query_data[3];
  for (int c = 0; c < 3; ++c) query_data[c] = static_cast<float>(scene_.images[centre].gps_enu[c]);
  const flann::Matrix<float> query(query_data, 1, 3);
  std::vector<int> indices(k);
  std::vector<float> distances(k);
  flann::Matrix<int> index_matrix(indices.data(), 1, k);
  flann::Matrix<float> distance_matrix(distances.data(), 1, k);
  gps_index_->index->knnSearch(query, index_matrix, distance_matrix, k, flann::SearchParams(-1));
  std::vector<uint32_t> images;
  for (const int index : indices) images.push_back(candidates_[index]);
  return images;
}

namespace {

// Camera j's targets: `rotation` as a unit quaternion with w >= 0 into
// q[4j, 4j + 4), and `centre` as its normalised offset from camera j's GPS
// into d[3j, 3j + 3).
void WriteCameraTargets(const ClusterInput& input, size_t j, const Eigen::Matrix3d& rotation,
                        const Eigen::Vector3d& centre, float* q, float* d) {
  Eigen::Quaterniond quat(rotation);
  quat.normalize();
  if (quat.w() < 0) quat.coeffs() *= -1.0;
  q[4 * j] = static_cast<float>(quat.w());
  q[4 * j + 1] = static_cast<float>(quat.x());
  q[4 * j + 2] = static_cast<float>(quat.y());
  q[4 * j + 3] = static_cast<float>(quat.z());
  const Eigen::Vector3d offset = input.gps_normalization.Normalize(centre) -
                                 input.gps_normalization.Normalize(input.gps_enu[j]);
  for (int c = 0; c < 3; ++c) d[3 * j + c] = static_cast<float>(offset[c]);
}

}  // namespace

TrainingSample MakeSample(const TrainingBlock& block, ClusterInput input) {
  TrainingSample sample;
  const int64_t nnz = static_cast<int64_t>(input.NumObservations());
  const int64_t m = static_cast<int64_t>(input.NumCameras());
  sample.labels = torch::empty({nnz}, torch::kFloat32);
  float* labels = sample.labels.data_ptr<float>();
  for (int64_t i = 0; i < nnz; ++i) {
    const ClusterObservation& obs = input.observations[i];
    labels[i] = block.Label(obs.track_index, obs.observation_index) ? 1.0f : 0.0f;
  }
  sample.target_quats = torch::empty({m, 4}, torch::kFloat32);
  sample.target_offsets = torch::empty({m, 3}, torch::kFloat32);
  float* q = sample.target_quats.data_ptr<float>();
  float* d = sample.target_offsets.data_ptr<float>();
  for (int64_t j = 0; j < m; ++j) {
    const uint32_t image = input.image_indices[j];
    sample.target_centers.push_back(block.TargetCenter(image));
    WriteCameraTargets(input, j, block.TargetRotation(image), block.TargetCenter(image), q, d);
  }
  sample.input = std::move(input);
  return sample;
}

void TurnAboutVertical(double yaw, TrainingSample* sample) {
  ClusterInput& input = sample->input;
  const Eigen::Matrix3d turn = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Vector3d pivot = input.gps_normalization.centre;
  const auto turned = [&](const Eigen::Vector3d& x) -> Eigen::Vector3d {
    return pivot + turn * (x - pivot);
  };
  for (Eigen::Vector3d& gps : input.gps_enu) gps = turned(gps);
  for (Eigen::Vector3d& centre : sample->target_centers) centre = turned(centre);
  input.gps_normalization = ComputeGpsNormalization(input.gps_enu);
  float* q = sample->target_quats.data_ptr<float>();
  float* d = sample->target_offsets.data_ptr<float>();
  for (size_t j = 0; j < input.NumCameras(); ++j) {
    const Eigen::Quaterniond target(q[4 * j], q[4 * j + 1], q[4 * j + 2], q[4 * j + 3]);
    WriteCameraTargets(input, j, target.toRotationMatrix() * turn.transpose(),
                       sample->target_centers[j], q, d);
  }
}

namespace {

// Random relabelling of the points; observations stay camera-major.
void PermutePoints(ClusterInput* input, std::mt19937_64* rng) {
  std::vector<uint32_t> permutation(input->NumPoints());
  std::iota(permutation.begin(), permutation.end(), 0u);
  std::shuffle(permutation.begin(), permutation.end(), *rng);
  std::vector<uint32_t> tracks(input->NumPoints());
  for (size_t n = 0; n < permutation.size(); ++n) tracks[permutation[n]] = input->track_indices[n];
  input->track_indices = std::move(tracks);
  for (ClusterObservation& obs : input->observations) obs.point = permutation[obs.point];
}

}  // namespace

namespace {

ClusterInput DrawClusterInput(const TrainingBlock& block, const SampleOptions& options,
                              std::mt19937_64* rng) {
  const std::vector<uint32_t>& candidates = block.candidate_images();
  const int max_images = std::min<int>(options.max_images, static_cast<int>(candidates.size()));
  const int min_images = std::min(options.min_images, max_images);
  const uint32_t centre =
      candidates[std::uniform_int_distribution<size_t>(0, candidates.size() - 1)(*rng)];
  const int num_images = std::uniform_int_distribution<int>(min_images, max_images)(*rng);
  std::vector<uint32_t> images = block.NearestByGps(centre, num_images);
  if (options.augment) std::shuffle(images.begin(), images.end(), *rng);

  ClusterOptions cluster_options;
  cluster_options.max_tracks = options.max_tracks;
  cluster_options.subsample_seed = (*rng)();
  ClusterInput input = BuildClusterInput(block.scene(), images, cluster_options);
  // Drop cameras that see too few tracks (their pose is unobservable), once.
  std::vector<int> tracks_per_camera(input.NumCameras(), 0);
  for (const ClusterObservation& obs : input.observations) ++tracks_per_camera[obs.camera];
  std::vector<uint32_t> kept;
  for (size_t m = 0; m < images.size(); ++m) {
    if (tracks_per_camera[m] >= options.min_camera_tracks) kept.push_back(images[m]);
  }
  if (kept.size() != images.size() && kept.size() >= 2) {
    input = BuildClusterInput(block.scene(), kept, cluster_options);
  }
  return input;
}

}  // namespace

TrainingSample DrawSample(const TrainingBlock& block, const SampleOptions& options,
                          std::mt19937_64* rng) {
  // A neighbourhood can share no track (sparse keypoints, a gap between
  // flights): its empty BCE mean is NaN, and one such step turned every
  // weight into NaN (the 2026-12-20 run at step 6651). Draw again instead;
  // clusters with observations are drawn exactly as before.
  constexpr int kMaxDraws = 20;
  for (int draw = 0; draw < kMaxDraws; ++draw) {
    ClusterInput input = DrawClusterInput(block, options, rng);
    if (input.NumObservations() == 0) continue;
    if (options.augment) PermutePoints(&input, rng);
    TrainingSample sample = MakeSample(block, std::move(input));
    if (options.augment && options.turn_about_vertical) {
      TurnAboutVertical(std::uniform_real_distribution<double>(-M_PI, M_PI)(*rng), &sample);
    }
    return sample;
  }
  throw Error(block.dir() + ": " + std::to_string(kMaxDraws) +
              " drawn clusters in a row share no track (no training sample)");
}

}  // namespace deepaat
