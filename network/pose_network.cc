#include "network/pose_network.h"

#include <Eigen/Geometry>

namespace deepaat {

ClusterPrediction MakeClusterPrediction(const ClusterInput& input, const NetworkOptions& options,
                                        std::vector<float> inlier_scores,
                                        RotationOutput rotation_output,
                                        const std::vector<float>& rotations,
                                        const std::vector<float>& offsets) {
  ClusterPrediction prediction;
  prediction.inlier_threshold = options.inlier_threshold;
  prediction.inlier_scores = std::move(inlier_scores);
  const GpsNormalization& normalization = input.gps_normalization;
  const int size = RotationOutputSize(rotation_output);
  for (size_t m = 0; m < input.NumCameras(); ++m) {
    const Eigen::Matrix3d rotation =
        RotationFromNetworkOutput(rotation_output, &rotations[size * m]);
    Eigen::Vector4d qvec;
    if (rotation_output == RotationOutput::kQuaternion) {
      qvec = Eigen::Vector4d(rotations[4 * m], rotations[4 * m + 1], rotations[4 * m + 2],
                             rotations[4 * m + 3])
                 .normalized();
    } else {
      const Eigen::Quaterniond quaternion(rotation);
      qvec = Eigen::Vector4d(quaternion.w(), quaternion.x(), quaternion.y(), quaternion.z());
    }
    if (qvec[0] < 0) qvec = -qvec;
    prediction.qvecs.push_back(qvec);
    prediction.rotations.push_back(rotation);
    const Eigen::Vector3d offset(offsets[3 * m], offsets[3 * m + 1], offsets[3 * m + 2]);
    prediction.centers.push_back(
        normalization.Denormalize(normalization.Normalize(input.gps_enu[m]) + offset));
  }
  return prediction;
}

std::string DefaultWeightsPath() {
  return std::string(DEEPAAT_NETWORK_WEIGHTS_DIR) + "/deepaat_default.weights";
}

}  // namespace deepaat
