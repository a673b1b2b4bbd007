#include "network/tensors.h"

namespace deepaat {

ModelInput ToModelInput(const ClusterInput& input, double descriptor_scale) {
  const int64_t nnz = static_cast<int64_t>(input.NumObservations());
  const int64_t m = static_cast<int64_t>(input.NumCameras());
  torch::Tensor cam_idx = torch::empty({nnz}, torch::kInt64);
  torch::Tensor pt_idx = torch::empty({nnz}, torch::kInt64);
  int64_t* cam = cam_idx.data_ptr<int64_t>();
  int64_t* pt = pt_idx.data_ptr<int64_t>();
  for (int64_t i = 0; i < nnz; ++i) {
    cam[i] = input.observations[i].camera;
    pt[i] = input.observations[i].point;
  }
  ModelInput model_input;
  model_input.structure =
      SparseStructure(cam_idx, pt_idx, m, static_cast<int64_t>(input.NumPoints()));
  model_input.measurements =
      torch::from_blob(const_cast<float*>(input.measurements.data()), {nnz, 2}, torch::kFloat32)
          .clone();
  std::vector<uint8_t> descriptors = input.CopyDescriptors();
  model_input.descriptors = torch::from_blob(descriptors.data(), {nnz, 128}, torch::kUInt8)
                                .to(torch::kFloat32)
                                .mul_(descriptor_scale);
  model_input.gps = torch::empty({m, 3}, torch::kFloat32);
  float* gps = model_input.gps.data_ptr<float>();
  for (int64_t j = 0; j < m; ++j) {
    const Eigen::Vector3d x = input.gps_normalization.Normalize(input.gps_enu[j]);
    for (int c = 0; c < 3; ++c) gps[3 * j + c] = static_cast<float>(x[c]);
  }
  return model_input;
}

}  // namespace deepaat
