#pragma once
// How the network's pose decoder outputs a camera rotation (world->camera),
// an architecture option stored in the weights file ("rotation_output"):
// - quaternion: 4 values, normalised (the shipped weights). A nadir camera's
//   rotation is a half turn about a horizontal axis, so w ~ 0: the sign
//   convention w >= 0 (COLMAP's) flips the quaternion at every heading
//   where w crosses 0, and a continuous one flips sign over a full turn of
//   heading; either way no continuous map from the images can produce it.
// - 6d (Zhou et al., CVPR 2019): the first two columns of R; Gram-Schmidt
//   takes any two independent 3-vectors back to a rotation, and R -> 6d is
//   continuous everywhere, so every heading is an ordinary value.
#include <Eigen/Core>
#include <string>

namespace deepaat {

enum class RotationOutput { kQuaternion, kSixD };

// Values per camera: 4 or 6.
int RotationOutputSize(RotationOutput output);
// "quaternion" / "6d", as the weights file's JSON spells it.
std::string RotationOutputName(RotationOutput output);
// Throws deepaat::Error naming `source` for a value other than those two.
RotationOutput RotationOutputFromName(const std::string& name, const std::string& source);

using SixD = Eigen::Matrix<double, 6, 1>;

// The first two columns of R, stacked.
SixD SixDFromRotation(const Eigen::Matrix3d& rotation);
// Gram-Schmidt: b1 = a1/|a1|, b2 = (a2 - (b1.a2) b1)/|..|, b3 = b1 x b2.
// Exact inverse of SixDFromRotation; any a1, a2 that are not parallel give
// a rotation.
Eigen::Matrix3d RotationFromSixD(const SixD& values);

// The rotation of one camera's raw network output (`values` holds
// RotationOutputSize(output) floats): a quaternion (w, x, y, z) is
// normalised, a 6-D vector goes through Gram-Schmidt.
Eigen::Matrix3d RotationFromNetworkOutput(RotationOutput output, const float* values);

}  // namespace deepaat
