#include "mapper/sim/matching.h"

#include <algorithm>
#include <cmath>
#include <functional>

#include "colmap_ext/geometry/pose.h"
#include "mapper/sim/random.h"

namespace deepaat::sim {
namespace {

// Sorted (point index, keypoint index) of the point keypoints of an image.
std::vector<std::pair<uint32_t, uint32_t>> PointKeypoints(const SimulatedImage& image) {
  std::vector<std::pair<uint32_t, uint32_t>> list;
  for (size_t k = 0; k < image.keypoints.size(); ++k) {
    if (image.keypoints[k].kind == KeypointKind::kPoint) {
      list.emplace_back(image.keypoints[k].point_index, static_cast<uint32_t>(k));
    }
  }
  std::sort(list.begin(), list.end());
  return list;
}

class PairMatcher {
 public:
  explicit PairMatcher(SimulatedSurvey* survey)
      : survey_(*survey), options_(survey->options.matching) {
    point_keypoints_.reserve(survey_.images.size());
    for (const SimulatedImage& image : survey_.images)
      point_keypoints_.push_back(PointKeypoints(image));
    for (const SimulatedImage& image : survey_.images) {
      clutter_.emplace_back();
      for (size_t k = 0; k < image.keypoints.size(); ++k) {
        if (image.keypoints[k].kind == KeypointKind::kClutter) {
          clutter_.back().push_back(static_cast<uint32_t>(k));
        }
      }
    }
    used_.resize(survey_.images.size());
    labelled_.resize(survey_.images.size());
  }

  // The correspondences of points detected in both images that the
  // descriptor matcher finds (match_recall); `only_in_i` gets the point
  // keypoints of i without a partner in j. Deterministic per pair index.
  std::vector<std::pair<uint32_t, uint32_t>> TrueMatches(uint32_t i, uint32_t j,
                                                         std::mt19937_64& rng,
                                                         std::vector<uint32_t>* only_in_i) const;
  // Marks a keypoint as labelled (in a match of a verifiable pair); true if
  // it was not before.
  bool Label(uint32_t image, uint32_t keypoint);

  // What wrong matches added to the labelled observations.
  struct WrongMatchCounts {
    size_t new_outliers = 0;
    size_t new_inliers = 0;
  };
  // True matches, then num_wrong(number of true matches) wrong matches,
  // then the rejected ones; fills `pair`.
  WrongMatchCounts Match(uint32_t i, uint32_t j, uint64_t pair_index,
                         const std::function<int(size_t)>& num_wrong, SimulatedPair* pair);

 private:
  bool Unused(uint32_t image, uint32_t keypoint) const { return used_[image][keypoint] != stamp_; }
  void Use(uint32_t image, uint32_t keypoint) { used_[image][keypoint] = stamp_; }
  // Picks an unused keypoint of `image` among `candidates` (a few tries).
  bool PickUnused(uint32_t image, const std::vector<uint32_t>& candidates, std::mt19937_64& rng,
                  uint32_t* keypoint) const;
  // A look-alike position in image j for keypoint k of image i: on the
  // epipolar line (within the verification threshold) but at a wrong depth.
  bool PlaceWrongMatch(uint32_t i, uint32_t k, uint32_t j, bool repeated_texture,
                       std::mt19937_64& rng, Eigen::Vector2d* position) const;
  // Up to `num_wrong` wrong matches of pair (i, j), appended to `verified`.
  void AddWrongMatches(uint32_t i, uint32_t j, const std::vector<uint32_t>& only_in_i,
                       int num_wrong, std::mt19937_64& rng,
                       std::vector<std::pair<uint32_t, uint32_t>>* verified, SimulatedPair* pair,
                       WrongMatchCounts* counts);
  // The keypoint a wrong match puts at `position` in image j for keypoint k
  // of image i: its descriptor prototype, scale and orientation.
  SimKeypoint LookAlike(uint32_t i, uint32_t k, uint32_t j, const Eigen::Vector2d& position,
                        std::mt19937_64& rng) const;
  std::vector<std::pair<uint32_t, uint32_t>> RejectedMatches(uint32_t i, uint32_t j,
                                                             size_t num_verified,
                                                             std::mt19937_64& rng);

  SimulatedSurvey& survey_;
  const MatchingOptions& options_;
  std::vector<std::vector<std::pair<uint32_t, uint32_t>>> point_keypoints_;
  std::vector<std::vector<uint32_t>> clutter_;  // clutter keypoints per image
  std::vector<std::vector<uint32_t>> used_;     // stamp of the pair that used a keypoint
  std::vector<std::vector<bool>> labelled_;
  uint32_t stamp_ = 0;
};

bool PairMatcher::PickUnused(uint32_t image, const std::vector<uint32_t>& candidates,
                             std::mt19937_64& rng, uint32_t* keypoint) const {
  if (candidates.empty()) return false;
  for (int attempt = 0; attempt < 5; ++attempt) {
    const uint32_t k =
        candidates[std::uniform_int_distribution<size_t>(0, candidates.size() - 1)(rng)];
    if (Unused(image, k)) {
      *keypoint = k;
      return true;
    }
  }
  return false;
}

bool PairMatcher::PlaceWrongMatch(uint32_t i, uint32_t k, uint32_t j, bool repeated_texture,
                                  std::mt19937_64& rng, Eigen::Vector2d* position) const {
  const SimKeypoint& source = survey_.images[i].keypoints[k];
  const CameraPose& pose_i = survey_.images[i].pose;
  const Eigen::Vector3d center = pose_i.Center();
  const Eigen::Vector2d normalized = survey_.camera.ImageToCam(Eigen::Vector2d(source.x, source.y));
  const Eigen::Vector3d ray = (pose_i.R.transpose() * normalized.homogeneous()).normalized();
  // Depth of what the keypoint sees: its 3D point, or the mean ground.
  double depth;
  Eigen::Vector2d true_position;
  bool has_true_position = false;
  if (source.kind == KeypointKind::kPoint) {
    const Eigen::Vector3d& X = survey_.points[source.point_index].xyz;
    depth = (X - center).norm();
    has_true_position = survey_.Project(j, X, &true_position);
  } else {
    if (ray.z() > -0.05) return false;
    depth = (survey_.terrain.MeanGroundHeight() - center.z()) / ray.z();
  }
  const double width = survey_.camera.width, height = survey_.camera.height;
  const double max_offset = 0.9 * options_.max_epipolar_error_px;
  for (int attempt = 0; attempt < 8; ++attempt) {
    double lambda;
    if (repeated_texture) {
      const double sign = Bernoulli(rng, 0.5) ? 1.0 : -1.0;
      lambda = depth * (1.0 + sign * Uniform(rng, 0.03, 0.3));
    } else {
      // Uniform in inverse depth = uniform along the epipolar line.
      lambda = 1.0 / Uniform(rng, 1.0 / (3.0 * depth), 1.0 / (0.3 * depth));
    }
    Eigen::Vector2d x, x_next;
    if (!survey_.Project(j, center + lambda * ray, &x) ||
        !survey_.Project(j, center + 1.001 * lambda * ray, &x_next)) {
      continue;
    }
    const Eigen::Vector2d tangent = x_next - x;
    if (tangent.norm() < 1e-9) continue;
    const Eigen::Vector2d across(-tangent.y() / tangent.norm(), tangent.x() / tangent.norm());
    x += std::clamp(Normal(rng, 0.35 * options_.max_epipolar_error_px), -max_offset, max_offset) *
         across;
    if (x.x() < 0 || x.y() < 0 || x.x() >= width || x.y() >= height) continue;
    if (has_true_position && (x - true_position).norm() < options_.min_outlier_error_px) continue;
    *position = x;
    return true;
  }
  return false;
}

std::vector<std::pair<uint32_t, uint32_t>> PairMatcher::TrueMatches(
    uint32_t i, uint32_t j, std::mt19937_64& rng, std::vector<uint32_t>* only_in_i) const {
  std::vector<std::pair<uint32_t, uint32_t>> matches;
  const auto& list_i = point_keypoints_[i];
  const auto& list_j = point_keypoints_[j];
  size_t b = 0;
  for (size_t a = 0; a < list_i.size(); ++a) {
    while (b < list_j.size() && list_j[b].first < list_i[a].first) ++b;
    if (b < list_j.size() && list_j[b].first == list_i[a].first) {
      if (Bernoulli(rng, options_.match_recall))
        matches.emplace_back(list_i[a].second, list_j[b].second);
    } else if (only_in_i != nullptr) {
      only_in_i->push_back(list_i[a].second);
    }
  }
  return matches;
}

bool PairMatcher::Label(uint32_t image, uint32_t keypoint) {
  std::vector<bool>& flags = labelled_[image];
  if (flags.size() <= keypoint) flags.resize(survey_.images[image].keypoints.size(), false);
  if (flags[keypoint]) return false;
  flags[keypoint] = true;
  return true;
}

// Unsorted: ShuffleKeypoints renumbers and sorts them.
FeatureMatches ToMatrix(const std::vector<std::pair<uint32_t, uint32_t>>& rows) {
  FeatureMatches matches(rows.size(), 2);
  for (size_t r = 0; r < rows.size(); ++r) {
    matches(r, 0) = rows[r].first;
    matches(r, 1) = rows[r].second;
  }
  return matches;
}

PairMatcher::WrongMatchCounts PairMatcher::Match(uint32_t i, uint32_t j, uint64_t pair_index,
                                                 const std::function<int(size_t)>& num_wrong_for,
                                                 SimulatedPair* pair) {
  ++stamp_;
  WrongMatchCounts counts;
  std::mt19937_64 rng = MakeRng(survey_.options.seed, RngStream::kMatching, pair_index);
  for (uint32_t image : {i, j}) used_[image].resize(survey_.images[image].keypoints.size(), 0);
  pair->image_index1 = i;
  pair->image_index2 = j;
  std::vector<uint32_t> only_in_i;
  std::vector<std::pair<uint32_t, uint32_t>> verified = TrueMatches(i, j, rng, &only_in_i);
  for (const auto& match : verified) {
    Use(i, match.first);
    Use(j, match.second);
  }
  pair->num_true = static_cast<uint32_t>(verified.size());
  AddWrongMatches(i, j, only_in_i, num_wrong_for(verified.size()), rng, &verified, pair, &counts);
  std::vector<std::pair<uint32_t, uint32_t>> rejected = RejectedMatches(i, j, verified.size(), rng);

  // Geometric verification fails on too few inliers: then nothing is verified.
  if (static_cast<int>(verified.size()) < options_.min_num_inliers) {
    rejected.insert(rejected.end(), verified.begin(), verified.end());
    verified.clear();
  }
  pair->verified = ToMatrix(verified);
  pair->rejected = ToMatrix(rejected);
  return counts;
}

// Wrong matches that pass the epipolar check: a keypoint of i whose true
// partner is missing in j is matched with a look-alike near its epipolar
// line. They exist only where true matches make the pair plausible.
void PairMatcher::AddWrongMatches(uint32_t i, uint32_t j, const std::vector<uint32_t>& only_in_i,
                                  int num_wrong, std::mt19937_64& rng,
                                  std::vector<std::pair<uint32_t, uint32_t>>* verified,
                                  SimulatedPair* pair, WrongMatchCounts* counts) {
  // A few tries per wrong match: a source may have no room on its line.
  for (int attempt = 0; attempt < 3 * num_wrong && static_cast<int>(pair->num_wrong) < num_wrong;
       ++attempt) {
    const bool from_clutter = Bernoulli(rng, options_.clutter_outlier_fraction);
    const bool repeated = !from_clutter && Bernoulli(rng, options_.repeated_texture_fraction);
    uint32_t k;
    if (!PickUnused(i, from_clutter ? clutter_[i] : only_in_i, rng, &k)) continue;
    Eigen::Vector2d position;
    if (!PlaceWrongMatch(i, k, j, repeated, rng, &position)) continue;
    std::vector<SimKeypoint>& keypoints_j = survey_.images[j].keypoints;
    keypoints_j.push_back(LookAlike(i, k, j, position, rng));
    used_[j].push_back(stamp_);
    Use(i, k);
    verified->emplace_back(k, static_cast<uint32_t>(keypoints_j.size() - 1));
    ++pair->num_wrong;
    ++counts->new_outliers;  // the look-alike
    if (Label(i, k)) ++(from_clutter ? counts->new_outliers : counts->new_inliers);
  }
}

SimKeypoint PairMatcher::LookAlike(uint32_t i, uint32_t k, uint32_t j,
                                   const Eigen::Vector2d& position, std::mt19937_64& rng) const {
  const SimKeypoint& source = survey_.images[i].keypoints[k];
  // Orientation: the source's image direction carried through the world.
  const Eigen::Vector3d world_dir =
      survey_.images[i].pose.R.transpose() *
      Eigen::Vector3d(std::cos(source.orientation), std::sin(source.orientation), 0.0);
  const Eigen::Vector3d dir_j = survey_.images[j].pose.R * world_dir;
  SimKeypoint look_alike;
  look_alike.prototype_key = source.prototype_key;
  look_alike.x = static_cast<float>(position.x());
  look_alike.y = static_cast<float>(position.y());
  look_alike.scale = static_cast<float>(source.scale * std::exp(Normal(rng, 0.15)));
  look_alike.orientation = static_cast<float>(std::atan2(dir_j.y(), dir_j.x()) + Normal(rng, 0.1));
  look_alike.kind = KeypointKind::kWrongMatch;
  return look_alike;
}

// Putative matches that fail verification: random keypoint pairs far from
// the epipolar line, rejected_ratio of all putative ones.
std::vector<std::pair<uint32_t, uint32_t>> PairMatcher::RejectedMatches(uint32_t i, uint32_t j,
                                                                        size_t num_verified,
                                                                        std::mt19937_64& rng) {
  std::vector<std::pair<uint32_t, uint32_t>> rejected;
  const double q = options_.rejected_ratio;
  const int num_rejected = StochasticRound(rng, num_verified * q / (1.0 - q));
  const uint32_t num_i = static_cast<uint32_t>(survey_.images[i].keypoints.size());
  const uint32_t num_j = static_cast<uint32_t>(survey_.images[j].keypoints.size());
  for (int n = 0; n < num_rejected && num_i > 0 && num_j > 0; ++n) {
    for (int attempt = 0; attempt < 4; ++attempt) {
      const uint32_t ki = std::uniform_int_distribution<uint32_t>(0, num_i - 1)(rng);
      const uint32_t kj = std::uniform_int_distribution<uint32_t>(0, num_j - 1)(rng);
      if (!Unused(i, ki) || !Unused(j, kj)) continue;
      const SimKeypoint& pi = survey_.images[i].keypoints[ki];
      const SimKeypoint& pj = survey_.images[j].keypoints[kj];
      if (EpipolarDistancePx(survey_, i, Eigen::Vector2d(pi.x, pi.y), j,
                             Eigen::Vector2d(pj.x, pj.y)) <= options_.max_epipolar_error_px) {
        continue;
      }
      rejected.emplace_back(ki, kj);
      Use(i, ki);
      Use(j, kj);
      break;
    }
  }
  return rejected;
}

}  // namespace

std::vector<std::pair<uint32_t, uint32_t>> SelectImagePairs(
    const std::vector<Eigen::Vector3d>& gps_positions, int max_num_neighbors,
    double max_distance_m) {
  std::vector<std::pair<uint32_t, uint32_t>> pairs;
  std::vector<std::pair<double, uint32_t>> neighbors;
  const double max_squared = max_distance_m * max_distance_m;
  for (uint32_t i = 0; i < gps_positions.size(); ++i) {
    neighbors.clear();
    for (uint32_t j = 0; j < gps_positions.size(); ++j) {
      // spatial_matcher's default ignore_z: horizontal distance only.
      const double d = (gps_positions[i] - gps_positions[j]).head<2>().squaredNorm();
      if (j != i && d <= max_squared) neighbors.emplace_back(d, j);
    }
    const size_t keep = std::min<size_t>(neighbors.size(), std::max(0, max_num_neighbors));
    std::partial_sort(neighbors.begin(), neighbors.begin() + keep, neighbors.end());
    for (size_t n = 0; n < keep; ++n) {
      const uint32_t j = neighbors[n].second;
      pairs.emplace_back(std::min(i, j), std::max(i, j));
    }
  }
  std::sort(pairs.begin(), pairs.end());
  pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
  return pairs;
}

Eigen::Matrix3d EssentialMatrix(const CameraPose& pose1, const CameraPose& pose2) {
  const Eigen::Matrix3d R = pose2.R * pose1.R.transpose();
  const Eigen::Vector3d t = pose2.t - R * pose1.t;
  return EssentialMatrixFromPose(R, t);
}

double EpipolarDistancePx(const SimulatedSurvey& survey, size_t image1, const Eigen::Vector2d& x1,
                          size_t image2, const Eigen::Vector2d& x2) {
  const Eigen::Matrix3d E = EssentialMatrix(survey.images[image1].pose, survey.images[image2].pose);
  const Eigen::Vector3d n1 = survey.camera.ImageToCam(x1).homogeneous();
  const Eigen::Vector3d n2 = survey.camera.ImageToCam(x2).homogeneous();
  const Eigen::Vector3d line = E * n1;
  return std::abs(n2.dot(line)) / line.head<2>().norm() * survey.camera.params[0];
}

void MatchImages(SimulatedSurvey* survey) {
  std::vector<Eigen::Vector3d> gps;
  for (const SimulatedImage& image : survey->images) gps.push_back(image.gps_enu);
  const auto pairs = SelectImagePairs(gps, survey->options.matching.max_num_neighbors,
                                      survey->options.matching.max_distance_m);
  PairMatcher matcher(survey);
  // The option is the share of outlier observations among the labelled
  // ones. Count the keypoints that true matches of verifiable pairs label
  // (a keypoint in several matches is one observation), then steer the
  // number of wrong matches per pair so that the running share follows it:
  // a wrong match adds a look-alike, and its source if not labelled yet.
  const MatchingOptions& options = survey->options.matching;
  size_t num_true = 0, num_inliers = 0;
  for (size_t p = 0; p < pairs.size(); ++p) {
    std::mt19937_64 rng = MakeRng(survey->options.seed, RngStream::kMatching, p);
    const auto matches = matcher.TrueMatches(pairs[p].first, pairs[p].second, rng, nullptr);
    if (static_cast<int>(matches.size()) < options.min_num_inliers) continue;
    num_true += matches.size();
    for (const auto& match : matches) {
      num_inliers += matcher.Label(pairs[p].first, match.first);
      num_inliers += matcher.Label(pairs[p].second, match.second);
    }
  }
  const double odds = options.outlier_ratio / (1.0 - options.outlier_ratio);
  const double wrong_per_true =
      num_true == 0 ? 0.0
                    : odds * num_inliers / (1.0 + options.clutter_outlier_fraction) / num_true;
  survey->pairs.assign(pairs.size(), SimulatedPair());
  size_t true_done = 0, num_outliers = 0;
  const auto num_wrong_for = [&](size_t n_true) {
    if (static_cast<int>(n_true) < options.min_num_inliers || num_true == 0) return 0;
    true_done += n_true;
    const double target = odds * num_inliers * static_cast<double>(true_done) / num_true;
    const double wanted = (target - num_outliers) / (1.0 + options.clutter_outlier_fraction);
    return static_cast<int>(std::lround(std::clamp(wanted, 0.0, 3.0 * wrong_per_true * n_true)));
  };
  for (size_t p = 0; p < pairs.size(); ++p) {
    const auto counts =
        matcher.Match(pairs[p].first, pairs[p].second, p, num_wrong_for, &survey->pairs[p]);
    num_outliers += counts.new_outliers;
    num_inliers += counts.new_inliers;
  }
}

}  // namespace deepaat::sim
