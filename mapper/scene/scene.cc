#include "mapper/scene/scene.h"

#include <Eigen/Cholesky>

namespace deepaat {

Eigen::Matrix3d GpsSqrtInformation(const Eigen::Matrix3d& covariance) {
  const Eigen::LLT<Eigen::Matrix3d> llt(covariance);
  return llt.matrixL().solve(Eigen::Matrix3d::Identity());
}

size_t Scene::NumObservations() const {
  size_t num = 0;
  for (const Track& track : tracks) num += track.observations.size();
  return num;
}

}  // namespace deepaat
