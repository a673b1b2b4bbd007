#include "network/rotation_representation.h"

#include <Eigen/Geometry>

#include "colmap_ext/util/error.h"

namespace deepaat {

int RotationOutputSize(RotationOutput output) { return output == RotationOutput::kSixD ? 6 : 4; }

std::string RotationOutputName(RotationOutput output) {
  return output == RotationOutput::kSixD ? "6d" : "quaternion";
}

RotationOutput RotationOutputFromName(const std::string& name, const std::string& source) {
  if (name == "quaternion") return RotationOutput::kQuaternion;
  if (name == "6d") return RotationOutput::kSixD;
  throw Error(source + ": unknown rotation_output '" + name +
              "' (this build knows quaternion, 6d)");
}

SixD SixDFromRotation(const Eigen::Matrix3d& rotation) {
  SixD values;
  values << rotation.col(0), rotation.col(1);
  return values;
}

Eigen::Matrix3d RotationFromSixD(const SixD& values) {
  const Eigen::Vector3d b1 = values.head<3>().normalized();
  const Eigen::Vector3d a2 = values.tail<3>();
  const Eigen::Vector3d b2 = (a2 - b1.dot(a2) * b1).normalized();
  Eigen::Matrix3d rotation;
  rotation << b1, b2, b1.cross(b2);
  return rotation;
}

Eigen::Matrix3d RotationFromNetworkOutput(RotationOutput output, const float* values) {
  if (output == RotationOutput::kSixD) {
    SixD six;
    for (int k = 0; k < 6; ++k) six[k] = values[k];
    return RotationFromSixD(six);
  }
  return Eigen::Quaterniond(values[0], values[1], values[2], values[3])
      .normalized()
      .toRotationMatrix();
}

}  // namespace deepaat
