#pragma once
// Renders the cameras of a simulated survey as photos: each pixel's ray is
// cast against the height field and the buildings (mapper/sim/terrain.h),
// coloured by the procedural texture, shaded by a sun with building
// shadows, then blurred, exposed and noised like a small drone camera. The
// true camera (focal, principal point, SIMPLE_RADIAL k) maps rays to pixels,
// so a model of the photos can be checked against the exact truth.
#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <vector>

#include "mapper/sim/procedural_texture.h"
#include "mapper/sim/survey.h"

namespace deepaat::sim {

struct SurfaceHit {
  double depth = 0.0;  // camera z of the hit (0: the ray sees the sky)
  Eigen::Vector3d xyz = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  SurfaceKind kind = SurfaceKind::kGround;
  int building = -1;
};

// First surface along a ray: the height field (bracketed regula falsi on
// ray height - ground height, exact while the ray falls more steeply than
// the ground rises, i.e. nadir and moderately oblique views) and the
// buildings in view (slab test on their boxes).
class SceneRayCaster {
 public:
  explicit SceneRayCaster(const Terrain& terrain);
  // Buildings within `margin_m` of the view of `pose` (the frustum between
  // the lowest ground and the highest roof).
  std::vector<int> BuildingsInView(const Camera& camera, const CameraPose& pose,
                                   double margin_m) const;
  // Ray center + t * direction with direction = R^T (x, y, 1), so t is the
  // camera depth. `depth_hint` (a neighbouring pixel's depth, or 0) only
  // speeds up the search.
  SurfaceHit Cast(const Eigen::Vector3d& center, const Eigen::Vector3d& direction,
                  const std::vector<int>& buildings, double depth_hint) const;
  // True if a building blocks the way from `xyz` towards the sun (unit
  // vector, sun.z() > 0).
  bool InBuildingShadow(const Eigen::Vector3d& xyz, const Eigen::Vector3d& sun,
                        const std::vector<int>& buildings) const;

 private:
  // A building's box with its rotation precomputed (the ray tests are hot).
  struct Box {
    Eigen::Vector2d center;
    double radius;  // of the footprint
    double cos_yaw, sin_yaw;
    double lo[3], hi[3];  // building-local x, y and world z
  };
  double GroundDepth(const Eigen::Vector3d& center, const Eigen::Vector3d& direction,
                     double depth_hint) const;
  // Entry depth into box `b` (inf if missed) beyond min_depth; the entry face's normal.
  double IntersectBox(int b, const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
                      double min_depth, Eigen::Vector3d* normal) const;
  const Terrain* terrain_;
  std::vector<Box> boxes_;
};

struct RenderedImage {
  cv::Mat bgr;    // CV_8UC3
  cv::Mat depth;  // CV_32F camera depth per pixel (metres), 0 = sky
};

class SurveyRenderer {
 public:
  explicit SurveyRenderer(const SimulatedSurvey& survey);
  // Deterministic for the survey's seed and options: same bytes every time.
  RenderedImage Render(size_t image_index) const;
  // The surface point seen at `pixel` (COLMAP pixel convention: the first
  // pixel's centre is (0.5, 0.5)) of image `image_index`, as the renderer
  // sees it; false where the ray sees the sky.
  bool BackProject(size_t image_index, const Eigen::Vector2d& pixel, Eigen::Vector3d* xyz) const;

 private:
  Eigen::Vector3f Shade(const SurfaceHit& hit, const std::vector<int>& shading_buildings) const;

  const SimulatedSurvey* survey_;
  SceneRayCaster caster_;
  ProceduralTexture texture_;
  Eigen::Vector3d sun_ = Eigen::Vector3d::UnitZ();        // towards the sun
  std::vector<Eigen::Vector2f> pixel_rays_;               // undistorted (x, y) of each pixel centre
  std::vector<std::vector<int>> buildings_in_view_;       // per image
  std::vector<std::vector<int>> buildings_shading_view_;  // per image: may cast shadows into it
};

}  // namespace deepaat::sim
