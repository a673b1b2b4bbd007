#include "mapper/sim/photo_labels.h"

#include <algorithm>
#include <cstdio>
#include <map>

#include "colmap_ext/util/error.h"
#include "mapper/scene/tracks.h"

namespace deepaat::sim {
namespace {

// Members of the largest pairwise-agreeing subset: drop the observation that
// disagrees with most of the others until all agree.
std::vector<bool> LargestAgreeingSet(const std::vector<std::vector<bool>>& agree) {
  const size_t n = agree.size();
  std::vector<bool> member(n, true);
  while (true) {
    size_t worst = n, worst_count = 0, size = 0;
    for (size_t i = 0; i < n; ++i) {
      if (!member[i]) continue;
      ++size;
      size_t count = 0;
      for (size_t j = 0; j < n; ++j) count += member[j] && j != i && !agree[i][j];
      if (count > worst_count) worst = i, worst_count = count;
    }
    if (worst == n) return size >= 2 ? member : std::vector<bool>(n, false);
    member[worst] = false;
  }
}

}  // namespace

std::vector<PhotoLabel> LabelPhotoMatches(const SimulatedSurvey& survey,
                                          const SurveyRenderer& renderer,
                                          const PhotoMatches& matches,
                                          const PhotoLabelOptions& options,
                                          PhotoLabelStats* stats) {
  std::vector<size_t> num_keypoints;
  for (const FeatureKeypoints& keypoints : matches.keypoints)
    num_keypoints.push_back(keypoints.rows());
  TrackBuilderOptions track_options;
  track_options.min_num_matches = 1;  // label every verified match
  const std::vector<Track> tracks =
      BuildTracks(num_keypoints, matches.pairs, matches.verified_matches, track_options);
  PhotoLabelStats local_stats;
  std::vector<PhotoLabel> labels;
  const double max_error2 = options.max_reprojection_error_px * options.max_reprojection_error_px;
  for (const Track& track : tracks) {
    const size_t n = track.observations.size();
    std::vector<Eigen::Vector2d> pixels(n);
    std::vector<Eigen::Vector3d> surface(n);
    std::vector<bool> has_surface(n);
    for (size_t k = 0; k < n; ++k) {
      const TrackObservation& o = track.observations[k];
      const FeatureKeypoints& keypoints = matches.keypoints[o.image_index];
      pixels[k] = Eigen::Vector2d(keypoints(o.point2D_idx, 0), keypoints(o.point2D_idx, 1));
      has_surface[k] =
          renderer.BackProject(matches.survey_images[o.image_index], pixels[k], &surface[k]);
      local_stats.num_without_surface += !has_surface[k];
    }
    // agree[a][b]: a's surface point reprojects near b's keypoint and vice versa.
    std::vector<std::vector<bool>> agree(n, std::vector<bool>(n, false));
    const auto lands_near = [&](size_t from, size_t to) {
      Eigen::Vector2d projection;
      return has_surface[from] &&
             survey.Project(matches.survey_images[track.observations[to].image_index],
                            surface[from], &projection) &&
             (projection - pixels[to]).squaredNorm() <= max_error2;
    };
    for (size_t a = 0; a < n; ++a) {
      for (size_t b = a + 1; b < n; ++b)
        agree[a][b] = agree[b][a] = lands_near(a, b) && lands_near(b, a);
    }
    const std::vector<bool> inlier = LargestAgreeingSet(agree);
    for (size_t k = 0; k < n; ++k) {
      const TrackObservation& o = track.observations[k];
      labels.push_back(
          {matches.image_ids[o.image_index], o.point2D_idx, static_cast<bool>(inlier[k])});
      local_stats.num_inliers += inlier[k];
    }
    ++local_stats.num_tracks;
    local_stats.num_observations += n;
  }
  std::sort(labels.begin(), labels.end(), [](const PhotoLabel& a, const PhotoLabel& b) {
    return std::make_pair(a.image_id, a.keypoint) < std::make_pair(b.image_id, b.keypoint);
  });
  if (stats != nullptr) *stats = local_stats;
  return labels;
}

PhotoMatches ReadPhotoMatches(const SimulatedSurvey& survey, const std::string& database_path) {
  std::map<std::string, size_t> survey_index;
  for (size_t i = 0; i < survey.images.size(); ++i) survey_index[survey.images[i].name] = i;
  const Database database(database_path);
  PhotoMatches matches;
  std::map<uint32_t, uint32_t> index_of_id;
  for (const DatabaseImage& image : database.ReadAllImages()) {
    const auto it = survey_index.find(image.name);
    if (it == survey_index.end()) {
      throw Error(database_path + ": image " + image.name + " is not a photo of this survey");
    }
    index_of_id[image.image_id] = static_cast<uint32_t>(matches.image_ids.size());
    matches.image_ids.push_back(image.image_id);
    matches.survey_images.push_back(it->second);
    matches.keypoints.push_back(database.ReadKeypoints(image.image_id));
  }
  for (const TwoViewGeometry& geometry : database.ReadTwoViewGeometries()) {
    if (geometry.inlier_matches.rows() == 0) continue;
    ImagePair pair;
    pair.image_index1 = index_of_id.at(geometry.image_id1);
    pair.image_index2 = index_of_id.at(geometry.image_id2);
    pair.num_inliers = static_cast<uint32_t>(geometry.inlier_matches.rows());
    pair.config = geometry.config;
    matches.pairs.push_back(pair);
    matches.verified_matches.push_back(geometry.inlier_matches);
  }
  return matches;
}

void WritePhotoLabels(const std::vector<PhotoLabel>& labels, const std::string& path) {
  FILE* file = std::fopen(path.c_str(), "wb");
  if (file == nullptr) throw Error("cannot create " + path);
  bool ok = true;
  for (const PhotoLabel& label : labels) {
    ok = ok &&
         std::fprintf(file, "%u %u %d\n", label.image_id, label.keypoint, label.inlier ? 1 : 0) > 0;
  }
  ok = std::fclose(file) == 0 && ok;
  if (!ok) throw Error("cannot write " + path);
}

}  // namespace deepaat::sim
