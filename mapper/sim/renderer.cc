#include "mapper/sim/renderer.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>

#include "mapper/sim/random.h"

namespace deepaat::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kInfinity = std::numeric_limits<double>::infinity();
// Buildings up to this far outside the frustum can still shade it.
constexpr double kShadowMarginM = 40.0;
const Eigen::Vector3f kSky(0.78f, 0.80f, 0.85f);

}  // namespace

SceneRayCaster::SceneRayCaster(const Terrain& terrain) : terrain_(&terrain) {
  for (const Building& b : terrain.buildings()) {
    boxes_.push_back({b.center,
                      b.half_size.norm(),
                      std::cos(b.yaw),
                      std::sin(b.yaw),
                      {-b.half_size.x(), -b.half_size.y(), b.base_z},
                      {b.half_size.x(), b.half_size.y(), b.top_z}});
  }
}

double SceneRayCaster::IntersectBox(int index, const Eigen::Vector3d& origin,
                                    const Eigen::Vector3d& direction, double min_depth,
                                    Eigen::Vector3d* normal) const {
  const Box& box = boxes_[index];
  const double c = box.cos_yaw, s = box.sin_yaw;
  const double ox = origin.x() - box.center.x(), oy = origin.y() - box.center.y();
  const double p[3] = {c * ox + s * oy, -s * ox + c * oy, origin.z()};
  const double d[3] = {c * direction.x() + s * direction.y(),
                       -s * direction.x() + c * direction.y(), direction.z()};
  double t_enter = -kInfinity, t_exit = kInfinity;
  int enter_axis = -1;
  for (int axis = 0; axis < 3; ++axis) {
    if (std::abs(d[axis]) < 1e-12) {
      if (p[axis] < box.lo[axis] || p[axis] > box.hi[axis]) return kInfinity;
      continue;
    }
    const double inv = 1.0 / d[axis];
    double t0 = (box.lo[axis] - p[axis]) * inv, t1 = (box.hi[axis] - p[axis]) * inv;
    if (t0 > t1) std::swap(t0, t1);
    if (t0 > t_enter) {
      t_enter = t0;
      enter_axis = axis;
    }
    t_exit = std::min(t_exit, t1);
    if (t_enter > t_exit) return kInfinity;
  }
  if (enter_axis < 0 || t_enter < min_depth) return kInfinity;
  if (normal != nullptr) {
    if (enter_axis == 2) {
      *normal = Eigen::Vector3d(0, 0, d[2] < 0 ? 1 : -1);
    } else {
      const double sign = d[enter_axis] < 0 ? 1 : -1;  // local axis x or y, back to the world
      *normal = enter_axis == 0 ? Eigen::Vector3d(sign * c, sign * s, 0)
                                : Eigen::Vector3d(-sign * s, sign * c, 0);
    }
  }
  return t_enter;
}

std::vector<int> SceneRayCaster::BuildingsInView(const Camera& camera, const CameraPose& pose,
                                                 double margin_m) const {
  const Eigen::Vector3d center = pose.Center();
  Eigen::AlignedBox2d box(center.head<2>());
  const double w = static_cast<double>(camera.width), h = static_cast<double>(camera.height);
  for (const Eigen::Vector2d& corner : {Eigen::Vector2d(0, 0), Eigen::Vector2d(w, 0),
                                        Eigen::Vector2d(0, h), Eigen::Vector2d(w, h)}) {
    const Eigen::Vector2d n = camera.ImageToCam(corner);
    const Eigen::Vector3d direction = pose.R.transpose() * Eigen::Vector3d(n.x(), n.y(), 1.0);
    for (const double z : {terrain_->MinHeight(), terrain_->MaxHeight()}) {
      // Rays that do not come down within 10x the height are cut there.
      double t = 10.0 * std::max(1.0, center.z() - terrain_->MinHeight());
      if (direction.z() < 0) t = std::min(t, (z - center.z()) / direction.z());
      box.extend((center + std::max(0.0, t) * direction).head<2>());
    }
  }
  std::vector<int> in_view;
  const std::vector<Building>& buildings = terrain_->buildings();
  for (size_t b = 0; b < buildings.size(); ++b) {
    const double reach = buildings[b].half_size.norm() + margin_m;
    if (box.exteriorDistance(buildings[b].center) <= reach) in_view.push_back(static_cast<int>(b));
  }
  return in_view;
}

double SceneRayCaster::GroundDepth(const Eigen::Vector3d& center, const Eigen::Vector3d& direction,
                                   double depth_hint) const {
  if (direction.z() >= -1e-9) return kInfinity;
  const auto above_ground = [&](double t) {
    const Eigen::Vector3d p = center + t * direction;
    return p.z() - terrain_->GroundHeight(p.x(), p.y());
  };
  // Bracket: the ray's depths at the highest and the lowest heights in the block.
  double a = std::max(0.0, (terrain_->MaxHeight() + 0.5 - center.z()) / direction.z());
  double b = (terrain_->MinHeight() - 0.5 - center.z()) / direction.z();
  if (b <= 0) return kInfinity;
  double fa = above_ground(a), fb = above_ground(b);
  if (depth_hint > a + 0.5 && depth_hint < b - 0.5) {
    const double f0 = above_ground(depth_hint - 0.5), f1 = above_ground(depth_hint + 0.5);
    if (f0 > 0 && f1 < 0) {
      a = depth_hint - 0.5, fa = f0;
      b = depth_hint + 0.5, fb = f1;
    }
  }
  if (fa <= 0) return a;  // camera below the ground
  // Illinois variant of regula falsi: keeps the bracket, converges fast.
  int side = 0;
  for (int iteration = 0; iteration < 60 && b - a > 1e-5; ++iteration) {
    const double t = (a * fb - b * fa) / (fb - fa);
    const double f = above_ground(t);
    if (std::abs(f) < 1e-6) return t;
    if (f > 0) {
      a = t, fa = f;
      if (side == 1) fb *= 0.5;
      side = 1;
    } else {
      b = t, fb = f;
      if (side == -1) fa *= 0.5;
      side = -1;
    }
  }
  return 0.5 * (a + b);
}

SurfaceHit SceneRayCaster::Cast(const Eigen::Vector3d& center, const Eigen::Vector3d& direction,
                                const std::vector<int>& buildings, double depth_hint) const {
  SurfaceHit hit;
  double depth = GroundDepth(center, direction, depth_hint);
  for (const int b : buildings) {
    Eigen::Vector3d normal;
    const double t = IntersectBox(b, center, direction, 0.0, &normal);
    if (t < depth) {
      depth = t;
      hit.building = b;
      hit.normal = normal;
      hit.kind = normal.z() > 0.5 ? SurfaceKind::kRoof : SurfaceKind::kWall;
    }
  }
  if (!std::isfinite(depth)) return hit;
  hit.depth = depth;
  hit.xyz = center + depth * direction;
  if (hit.building < 0) {
    const double step = 0.5;
    const double h = terrain_->GroundHeight(hit.xyz.x(), hit.xyz.y());
    const double hx = terrain_->GroundHeight(hit.xyz.x() + step, hit.xyz.y());
    const double hy = terrain_->GroundHeight(hit.xyz.x(), hit.xyz.y() + step);
    hit.normal = Eigen::Vector3d(-(hx - h) / step, -(hy - h) / step, 1.0).normalized();
  }
  return hit;
}

bool SceneRayCaster::InBuildingShadow(const Eigen::Vector3d& xyz, const Eigen::Vector3d& sun,
                                      const std::vector<int>& buildings) const {
  const double horizontal = std::hypot(sun.x(), sun.y()) / sun.z();  // per metre of rise
  for (const int b : buildings) {
    const Box& box = boxes_[b];
    const double rise = box.hi[2] - xyz.z();
    if (rise <= 0 || (box.center - xyz.head<2>()).norm() > box.radius + rise * horizontal) continue;
    if (std::isfinite(IntersectBox(b, xyz, sun, 1e-3, nullptr))) return true;
  }
  return false;
}

SurveyRenderer::SurveyRenderer(const SimulatedSurvey& survey)
    : survey_(&survey), caster_(survey.terrain), texture_(survey.options.seed, survey.terrain) {
  const RenderOptions& options = survey.options.render;
  const double elevation = options.sun_elevation_deg * kPi / 180;
  const double azimuth = options.sun_azimuth_deg * kPi / 180;  // clockwise from north
  sun_ = Eigen::Vector3d(std::sin(azimuth) * std::cos(elevation),
                         std::cos(azimuth) * std::cos(elevation), std::sin(elevation));
  for (const SimulatedImage& image : survey.images) {
    buildings_in_view_.push_back(caster_.BuildingsInView(survey.camera, image.pose, 1.0));
    buildings_shading_view_.push_back(
        caster_.BuildingsInView(survey.camera, image.pose, kShadowMarginM));
  }
  const Camera& camera = survey.camera;
  pixel_rays_.resize(camera.width * camera.height);
  for (uint64_t row = 0; row < camera.height; ++row) {
    for (uint64_t col = 0; col < camera.width; ++col) {
      const Eigen::Vector2d n = camera.ImageToCam(Eigen::Vector2d(col + 0.5, row + 0.5));
      pixel_rays_[row * camera.width + col] = n.cast<float>();
    }
  }
}

Eigen::Vector3f SurveyRenderer::Shade(const SurfaceHit& hit,
                                      const std::vector<int>& shading_buildings) const {
  Eigen::Vector3f albedo = Eigen::Vector3f::Zero();
  switch (hit.kind) {
    case SurfaceKind::kGround:
      albedo = texture_.Ground(hit.xyz.x(), hit.xyz.y());
      break;
    case SurfaceKind::kRoof:
      albedo = texture_.Roof(hit.building, hit.xyz);
      break;
    case SurfaceKind::kWall:
      albedo = texture_.Wall(hit.building, hit.xyz);
      break;
  }
  double light = std::max(0.0, hit.normal.dot(sun_));
  if (light > 0 && caster_.InBuildingShadow(hit.xyz + 0.01 * hit.normal, sun_, shading_buildings)) {
    light = 0;
  }
  return albedo * static_cast<float>(0.45 + 0.75 * light);
}

RenderedImage SurveyRenderer::Render(size_t image_index) const {
  const SimulatedImage& image = survey_->images[image_index];
  const RenderOptions& options = survey_->options.render;
  const int width = static_cast<int>(survey_->camera.width);
  const int height = static_cast<int>(survey_->camera.height);
  const Eigen::Vector3d center = image.pose.Center();
  const Eigen::Matrix3d to_world = image.pose.R.transpose();
  const std::vector<int>& buildings = buildings_in_view_[image_index];
  const std::vector<int>& shading = buildings_shading_view_[image_index];

  RenderedImage out;
  cv::Mat linear(height, width, CV_32FC3);
  out.depth.create(height, width, CV_32F);
  for (int row = 0; row < height; ++row) {
    double hint = 0.0;
    auto* pixels = linear.ptr<cv::Vec3f>(row);
    auto* depths = out.depth.ptr<float>(row);
    for (int col = 0; col < width; ++col) {
      const Eigen::Vector2f& n = pixel_rays_[static_cast<size_t>(row) * width + col];
      const Eigen::Vector3d direction = to_world * Eigen::Vector3d(n.x(), n.y(), 1.0);
      const SurfaceHit hit = caster_.Cast(center, direction, buildings, hint);
      const Eigen::Vector3f rgb = hit.depth > 0 ? Shade(hit, shading) : kSky;
      pixels[col] = cv::Vec3f(rgb.z(), rgb.y(), rgb.x());  // OpenCV's BGR
      depths[col] = static_cast<float>(hit.depth);
      if (hit.depth > 0 && hit.building < 0) hint = hit.depth;
    }
  }
  // The camera: optics and motion blur, exposure, sensor noise, 8 bits.
  CounterRng rng(
      HashKey(survey_->options.seed, static_cast<uint64_t>(RngStream::kRender), image_index));
  const double blur = options.blur_px * (0.8 + 0.4 * rng.Uniform01());
  if (blur > 0) cv::GaussianBlur(linear, linear, cv::Size(0, 0), blur);
  const double gain = 255.0 * std::exp(options.exposure_std * rng.ApproxNormal());
  out.bgr.create(height, width, CV_8UC3);
  for (int row = 0; row < height; ++row) {
    const auto* in = linear.ptr<cv::Vec3f>(row);
    auto* pixels = out.bgr.ptr<cv::Vec3b>(row);
    for (int col = 0; col < width; ++col) {
      for (int c = 0; c < 3; ++c) {
        const double value = gain * in[col][c] + options.noise_std * rng.ApproxNormal();
        pixels[col][c] = static_cast<uint8_t>(std::clamp(std::lround(value), 0L, 255L));
      }
    }
  }
  return out;
}

bool SurveyRenderer::BackProject(size_t image_index, const Eigen::Vector2d& pixel,
                                 Eigen::Vector3d* xyz) const {
  const CameraPose& pose = survey_->images[image_index].pose;
  const Eigen::Vector2d n = survey_->camera.ImageToCam(pixel);
  const SurfaceHit hit =
      caster_.Cast(pose.Center(), pose.R.transpose() * Eigen::Vector3d(n.x(), n.y(), 1.0),
                   buildings_in_view_[image_index], 0.0);
  if (hit.depth <= 0) return false;
  *xyz = hit.xyz;
  return true;
}

}  // namespace deepaat::sim
