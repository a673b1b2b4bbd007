#pragma once
// COLMAP camera models: ids, names and parameter order exactly as COLMAP 3.8
// (src/base/camera_models.h). Pixel convention: the centre of the top-left
// pixel is (0.5, 0.5), as in COLMAP keypoints.
//
// The projection templates are usable with ceres::Jet for bundle adjustment.
#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace deepaat {

enum class CameraModelId : int {
  kSimplePinhole = 0,  // f, cx, cy
  kPinhole = 1,        // fx, fy, cx, cy
  kSimpleRadial = 2,   // f, cx, cy, k
  kRadial = 3,         // f, cx, cy, k1, k2
  kOpenCV = 4,         // fx, fy, cx, cy, k1, k2, p1, p2
};

// Throws deepaat::Error for ids/names we do not support.
bool IsSupportedCameraModel(int model_id);
CameraModelId CameraModelFromId(int model_id);
CameraModelId CameraModelFromName(const std::string& name);
std::string CameraModelName(CameraModelId model);
int CameraModelNumParams(CameraModelId model);

// The one behind-the-camera rule, COLMAP's (src/base/projection.cc:
// HasPointPositiveDepth, CalculateSquaredReprojectionError): a point in
// camera coordinates projects iff its depth is at least machine epsilon.
inline bool InFrontOfCamera(const Eigen::Vector3d& point_in_camera) {
  return point_in_camera.z() >= std::numeric_limits<double>::epsilon();
}

struct Camera {
  uint32_t camera_id = 0;
  CameraModelId model = CameraModelId::kSimpleRadial;
  uint64_t width = 0;
  uint64_t height = 0;
  std::vector<double> params;
  bool has_prior_focal_length = false;

  // Pixel -> undistorted normalised image plane (x/z, y/z); iterative inverse
  // of the distortion.
  Eigen::Vector2d ImageToCam(const Eigen::Vector2d& pixel) const;
  // Normalised image plane -> distorted pixel.
  Eigen::Vector2d CamToImage(const Eigen::Vector2d& normalized) const;
  // Camera coordinates -> distorted pixel; false (pixel untouched) unless
  // InFrontOfCamera.
  bool ProjectToImage(const Eigen::Vector3d& point_in_camera, Eigen::Vector2d* pixel) const;
  double MeanFocalLength() const;
  // K = [fx 0 cx; 0 fy cy; 0 0 1] (distortion not included), as COLMAP's.
  Eigen::Matrix3d CalibrationMatrix() const;
  // Index lists into params, as COLMAP's focal_length_idxs etc.
  std::vector<int> FocalLengthIdxs() const;
  std::vector<int> PrincipalPointIdxs() const;
  std::vector<int> ExtraParamsIdxs() const;
  // Throws deepaat::Error if params.size() does not match the model.
  void Validate() const;
};

// Distortion offsets (du, dv) for a normalised point (u, v); the
// parameters are the model's extra params (after focal and principal point).
template <typename T>
void Distortion(CameraModelId model, const T* extra, T u, T v, T* du, T* dv) {
  switch (model) {
    case CameraModelId::kSimplePinhole:
    case CameraModelId::kPinhole:
      *du = T(0);
      *dv = T(0);
      return;
    case CameraModelId::kSimpleRadial: {
      const T r2 = u * u + v * v;
      const T radial = extra[0] * r2;
      *du = u * radial;
      *dv = v * radial;
      return;
    }
    case CameraModelId::kRadial: {
      const T r2 = u * u + v * v;
      const T radial = extra[0] * r2 + extra[1] * r2 * r2;
      *du = u * radial;
      *dv = v * radial;
      return;
    }
    case CameraModelId::kOpenCV: {
      const T k1 = extra[0], k2 = extra[1], p1 = extra[2], p2 = extra[3];
      const T u2 = u * u, uv = u * v, v2 = v * v;
      const T r2 = u2 + v2;
      const T radial = k1 * r2 + k2 * r2 * r2;
      *du = u * radial + T(2) * p1 * uv + p2 * (r2 + T(2) * u2);
      *dv = v * radial + T(2) * p2 * uv + p1 * (r2 + T(2) * v2);
      return;
    }
  }
  *du = T(0);
  *dv = T(0);
}

// Normalised (u, v) -> pixel (x, y) with all params of the model.
template <typename T>
void CamToImageT(CameraModelId model, const T* params, T u, T v, T* x, T* y) {
  T fx, fy, cx, cy;
  const T* extra = nullptr;
  switch (model) {
    case CameraModelId::kSimplePinhole:
    case CameraModelId::kSimpleRadial:
    case CameraModelId::kRadial:
      fx = fy = params[0];
      cx = params[1];
      cy = params[2];
      extra = params + 3;
      break;
    case CameraModelId::kPinhole:
    case CameraModelId::kOpenCV:
    default:
      fx = params[0];
      fy = params[1];
      cx = params[2];
      cy = params[3];
      extra = params + 4;
      break;
  }
  T du, dv;
  Distortion(model, extra, u, v, &du, &dv);
  *x = fx * (u + du) + cx;
  *y = fy * (v + dv) + cy;
}

}  // namespace deepaat
