#include "network/pose_network.h"

#include <Eigen/Geometry>

namespace deepaat {

ClusterPrediction MakeClusterPrediction(const ClusterInput& input, const NetworkOptions& options,
                                        std::vector<float> inlier_scores,
                                        const std::vector<float>& quats,
                                        const std::vector<float>& offsets) {
  ClusterPrediction prediction;
  prediction.inlier_threshold = options.inlier_threshold;
  prediction.inlier_scores = std::move(inlier_scores);
  const GpsNormalization& normalization = input.gps_normalization;
  for (size_t m = 0; m < input.NumCameras(); ++m) {
    Eigen::Vector4d qvec(quats[4 * m], quats[4 * m + 1], quats[4 * m + 2], quats[4 * m + 3]);
    qvec.normalize();
    if (qvec[0] < 0) qvec = -qvec;
    prediction.qvecs.push_back(qvec);
    prediction.rotations.push_back(
        Eigen::Quaterniond(qvec[0], qvec[1], qvec[2], qvec[3]).toRotationMatrix());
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
