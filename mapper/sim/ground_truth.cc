#include "mapper/sim/ground_truth.h"

#include <algorithm>

#include "mapper/scene/union_find.h"

namespace deepaat::sim {

void LabelKeypoints(SimulatedSurvey* survey) {
  std::vector<uint32_t> offsets(survey->images.size() + 1, 0);
  for (size_t i = 0; i < survey->images.size(); ++i) {
    offsets[i + 1] = offsets[i] + static_cast<uint32_t>(survey->images[i].keypoints.size());
  }
  UnionFind tracks(offsets.back());
  std::vector<bool> matched(offsets.back(), false);
  for (const SimulatedPair& pair : survey->pairs) {
    for (Eigen::Index r = 0; r < pair.verified.rows(); ++r) {
      const uint32_t a = offsets[pair.image_index1] + pair.verified(r, 0);
      const uint32_t b = offsets[pair.image_index2] + pair.verified(r, 1);
      matched[a] = matched[b] = true;
      tracks.Union(a, b);
    }
  }
  // (root, point) of every matched point keypoint; the most frequent point
  // per root is the track's point (ties: the smaller point index).
  std::vector<uint64_t> root_points;
  for (size_t i = 0; i < survey->images.size(); ++i) {
    const auto& keypoints = survey->images[i].keypoints;
    for (size_t k = 0; k < keypoints.size(); ++k) {
      const uint32_t id = offsets[i] + static_cast<uint32_t>(k);
      if (!matched[id] || keypoints[k].kind != KeypointKind::kPoint) continue;
      root_points.push_back((static_cast<uint64_t>(tracks.Find(id)) << 32) |
                            keypoints[k].point_index);
    }
  }
  std::sort(root_points.begin(), root_points.end());
  std::vector<uint32_t> track_point(offsets.back(), kNoPoint);  // indexed by root
  for (size_t begin = 0; begin < root_points.size();) {
    const uint32_t root = static_cast<uint32_t>(root_points[begin] >> 32);
    size_t best_count = 0;
    uint32_t best_point = kNoPoint;
    size_t end = begin;
    while (end < root_points.size() && (root_points[end] >> 32) == root) {
      size_t run = end;
      while (run < root_points.size() && root_points[run] == root_points[end]) ++run;
      if (run - end > best_count) {
        best_count = run - end;
        best_point = static_cast<uint32_t>(root_points[end] & 0xffffffffu);
      }
      end = run;
    }
    track_point[root] = best_point;
    begin = end;
  }
  survey->stats.num_labelled = 0;
  survey->stats.num_labelled_outliers = 0;
  for (size_t i = 0; i < survey->images.size(); ++i) {
    SimulatedImage& image = survey->images[i];
    image.labels.assign(image.keypoints.size(), KeypointLabel::kUnmatched);
    for (size_t k = 0; k < image.keypoints.size(); ++k) {
      const uint32_t id = offsets[i] + static_cast<uint32_t>(k);
      if (!matched[id]) continue;
      const SimKeypoint& keypoint = image.keypoints[k];
      const bool inlier = keypoint.kind == KeypointKind::kPoint &&
                          keypoint.point_index == track_point[tracks.Find(id)];
      image.labels[k] = inlier ? KeypointLabel::kInlier : KeypointLabel::kOutlier;
      ++survey->stats.num_labelled;
      if (!inlier) ++survey->stats.num_labelled_outliers;
    }
  }
}

SparseModel BuildReferenceModel(const SimulatedSurvey& survey) {
  SparseModel model;
  Camera camera = survey.camera;
  camera.camera_id = 1;
  model.cameras.push_back(camera);
  // (point, image, keypoint) of every inlier keypoint, grouped by point.
  struct Observation {
    uint32_t point, image, keypoint;
  };
  std::vector<Observation> observations;
  model.images.resize(survey.images.size());
  for (size_t i = 0; i < survey.images.size(); ++i) {
    const SimulatedImage& source = survey.images[i];
    ModelImage& image = model.images[i];
    image.image_id = source.image_id;
    image.camera_id = 1;
    image.name = source.name;
    image.SetPose(source.pose.R, source.pose.t);
    image.points2D.resize(source.keypoints.size());
    for (size_t k = 0; k < source.keypoints.size(); ++k) {
      image.points2D[k].xy = Eigen::Vector2d(source.keypoints[k].x, source.keypoints[k].y);
      if (source.labels[k] == KeypointLabel::kInlier) {
        observations.push_back(
            {source.keypoints[k].point_index, static_cast<uint32_t>(i), static_cast<uint32_t>(k)});
      }
    }
  }
  std::sort(observations.begin(), observations.end(),
            [](const Observation& a, const Observation& b) {
              return a.point != b.point ? a.point < b.point : a.image < b.image;
            });
  for (size_t begin = 0; begin < observations.size();) {
    size_t end = begin;
    while (end < observations.size() && observations[end].point == observations[begin].point) ++end;
    if (end - begin >= 2) {
      const SurfacePoint& source = survey.points[observations[begin].point];
      ModelPoint3D point;
      point.point3D_id = model.points3D.size() + 1;
      point.xyz = source.xyz;
      point.rgb << source.rgb[0], source.rgb[1], source.rgb[2];
      for (size_t o = begin; o < end; ++o) {
        point.track.push_back(
            {survey.images[observations[o].image].image_id, observations[o].keypoint});
        model.images[observations[o].image].points2D[observations[o].keypoint].point3D_id =
            point.point3D_id;
      }
      model.points3D.push_back(std::move(point));
    }
    begin = end;
  }
  model.RebuildIndex();
  model.UpdatePointErrors();
  return model;
}

}  // namespace deepaat::sim
