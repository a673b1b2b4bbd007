#include "colmap_ext/camera_models.h"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <limits>

#include "colmap_ext/util/error.h"

namespace deepaat {
namespace {

struct ModelInfo {
  CameraModelId id;
  const char* name;
  int num_params;
  std::vector<int> focal_idxs;
  std::vector<int> principal_point_idxs;
  std::vector<int> extra_idxs;
};

const std::vector<ModelInfo>& Models() {
  static const std::vector<ModelInfo> models = {
      {CameraModelId::kSimplePinhole, "SIMPLE_PINHOLE", 3, {0}, {1, 2}, {}},
      {CameraModelId::kPinhole, "PINHOLE", 4, {0, 1}, {2, 3}, {}},
      {CameraModelId::kSimpleRadial, "SIMPLE_RADIAL", 4, {0}, {1, 2}, {3}},
      {CameraModelId::kRadial, "RADIAL", 5, {0}, {1, 2}, {3, 4}},
      {CameraModelId::kOpenCV, "OPENCV", 8, {0, 1}, {2, 3}, {4, 5, 6, 7}},
  };
  return models;
}

const ModelInfo& Info(CameraModelId model) {
  for (const ModelInfo& info : Models()) {
    if (info.id == model) return info;
  }
  throw Error("unsupported camera model id " + std::to_string(static_cast<int>(model)));
}

// COLMAP's BaseCameraModel::IterativeUndistortion: Newton iterations with a
// central-difference Jacobian, solving x + d(x) = x0 for the undistorted x.
Eigen::Vector2d IterativeUndistortion(CameraModelId model, const double* extra,
                                      const Eigen::Vector2d& x0) {
  constexpr int kNumIterations = 100;
  constexpr double kMaxStepNorm = 1e-10;
  constexpr double kRelStepSize = 1e-6;
  Eigen::Vector2d x = x0;
  for (int i = 0; i < kNumIterations; ++i) {
    const double step0 =
        std::max(std::numeric_limits<double>::epsilon(), std::abs(kRelStepSize * x(0)));
    const double step1 =
        std::max(std::numeric_limits<double>::epsilon(), std::abs(kRelStepSize * x(1)));
    Eigen::Vector2d dx, dx_0b, dx_0f, dx_1b, dx_1f;
    Distortion(model, extra, x(0), x(1), &dx(0), &dx(1));
    Distortion(model, extra, x(0) - step0, x(1), &dx_0b(0), &dx_0b(1));
    Distortion(model, extra, x(0) + step0, x(1), &dx_0f(0), &dx_0f(1));
    Distortion(model, extra, x(0), x(1) - step1, &dx_1b(0), &dx_1b(1));
    Distortion(model, extra, x(0), x(1) + step1, &dx_1f(0), &dx_1f(1));
    Eigen::Matrix2d J;
    J(0, 0) = 1 + (dx_0f(0) - dx_0b(0)) / (2 * step0);
    J(0, 1) = (dx_1f(0) - dx_1b(0)) / (2 * step1);
    J(1, 0) = (dx_0f(1) - dx_0b(1)) / (2 * step0);
    J(1, 1) = 1 + (dx_1f(1) - dx_1b(1)) / (2 * step1);
    const Eigen::Vector2d step_x = J.inverse() * (x + dx - x0);
    x -= step_x;
    if (step_x.squaredNorm() < kMaxStepNorm) break;
  }
  return x;
}

}  // namespace

bool IsSupportedCameraModel(int model_id) {
  for (const ModelInfo& info : Models()) {
    if (static_cast<int>(info.id) == model_id) return true;
  }
  return false;
}

CameraModelId CameraModelFromId(int model_id) {
  if (!IsSupportedCameraModel(model_id)) {
    throw Error("unsupported camera model id " + std::to_string(model_id) +
                " (supported: 0 SIMPLE_PINHOLE, 1 PINHOLE, 2 SIMPLE_RADIAL, 3 RADIAL, 4 OPENCV)");
  }
  return static_cast<CameraModelId>(model_id);
}

CameraModelId CameraModelFromName(const std::string& name) {
  for (const ModelInfo& info : Models()) {
    if (name == info.name) return info.id;
  }
  throw Error("unsupported camera model '" + name +
              "' (supported: SIMPLE_PINHOLE, PINHOLE, SIMPLE_RADIAL, RADIAL, OPENCV)");
}

std::string CameraModelName(CameraModelId model) { return Info(model).name; }

int CameraModelNumParams(CameraModelId model) { return Info(model).num_params; }

void Camera::Validate() const {
  const int expected = CameraModelNumParams(model);
  if (static_cast<int>(params.size()) != expected) {
    throw Error("camera " + std::to_string(camera_id) + ": model " + CameraModelName(model) +
                " needs " + std::to_string(expected) + " params, got " +
                std::to_string(params.size()));
  }
}

std::vector<int> Camera::FocalLengthIdxs() const { return Info(model).focal_idxs; }
std::vector<int> Camera::PrincipalPointIdxs() const { return Info(model).principal_point_idxs; }
std::vector<int> Camera::ExtraParamsIdxs() const { return Info(model).extra_idxs; }

bool Camera::ProjectToImage(const Eigen::Vector3d& point_in_camera, Eigen::Vector2d* pixel) const {
  if (!InFrontOfCamera(point_in_camera)) return false;
  *pixel = CamToImage(point_in_camera.hnormalized());
  return true;
}

double Camera::MeanFocalLength() const {
  const std::vector<int>& idxs = Info(model).focal_idxs;
  double sum = 0;
  for (const int idx : idxs) sum += params.at(idx);
  return sum / idxs.size();
}

Eigen::Matrix3d Camera::CalibrationMatrix() const {
  const ModelInfo& info = Info(model);
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();
  K(0, 0) = params.at(info.focal_idxs.front());
  K(1, 1) = params.at(info.focal_idxs.back());
  K(0, 2) = params.at(info.principal_point_idxs[0]);
  K(1, 2) = params.at(info.principal_point_idxs[1]);
  return K;
}

Eigen::Vector2d Camera::CamToImage(const Eigen::Vector2d& normalized) const {
  Validate();
  Eigen::Vector2d pixel;
  CamToImageT(model, params.data(), normalized(0), normalized(1), &pixel(0), &pixel(1));
  return pixel;
}

Eigen::Vector2d Camera::ImageToCam(const Eigen::Vector2d& pixel) const {
  Validate();
  const ModelInfo& info = Info(model);
  const double fx = params[info.focal_idxs.front()];
  const double fy = params[info.focal_idxs.back()];
  const double cx = params[info.principal_point_idxs[0]];
  const double cy = params[info.principal_point_idxs[1]];
  const Eigen::Vector2d distorted((pixel(0) - cx) / fx, (pixel(1) - cy) / fy);
  if (info.extra_idxs.empty()) return distorted;
  return IterativeUndistortion(model, params.data() + info.extra_idxs.front(), distorted);
}

}  // namespace deepaat
