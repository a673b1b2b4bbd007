#pragma once
// Helpers of the mapper tests: running `deepaat`, reading its models in
// the reference's ENU frame.
#include <string>

#include "mapper/io/sparse_model_conversion.h"
#include "mapper/scene/enu_frame.h"
#include "mapper/scene/reconstruction.h"
#include "mapper/sfm/similarity_alignment.h"
#include "tests/test_util.h"

namespace deepaat::test {

// The rigid transform from the ENU frame at `from` to the ENU frame at `to`.
inline Sim3 EnuToEnu(const EnuFrame& from, const EnuFrame& to) {
  Sim3 sim3;
  sim3.R = to.EnuToEcefRotation().transpose() * from.EnuToEcefRotation();
  sim3.t = to.EnuToEcefRotation().transpose() *
           (from.EnuToEcef(Eigen::Vector3d::Zero()) - to.EnuToEcef(Eigen::Vector3d::Zero()));
  return sim3;
}

// Reads the model in DIR and expresses it in the ENU frame of
// reference_dir/origin.txt (both models carry an origin.txt).
inline Reconstruction ReadModelInFrameOf(const std::string& dir, const std::string& reference_dir) {
  Reconstruction model = ReadReconstruction(dir);
  const EnuFrame from = EnuFrame::Read(dir + "/origin.txt");
  const EnuFrame to = EnuFrame::Read(reference_dir + "/origin.txt");
  TransformModel(EnuToEnu(from, to), &model);
  model.RebuildIndex();
  return model;
}

// Figure after "Mean reprojection error: " in colmap model_analyzer output.
inline double ParseAnalyzerReprojectionError(const std::string& output) {
  const std::string key = "Mean reprojection error: ";
  const size_t at = output.find(key);
  return at == std::string::npos ? -1.0 : std::stod(output.substr(at + key.size()));
}

inline size_t ParseAnalyzerCount(const std::string& output, const std::string& key) {
  const size_t at = output.find(key + ": ");
  return at == std::string::npos ? 0 : std::stoul(output.substr(at + key.size() + 2));
}

}  // namespace deepaat::test
