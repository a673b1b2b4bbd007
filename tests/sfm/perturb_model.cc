// perturb_model IN OUT ROTATION_DEG TRANSLATION_M POINT_M [SEED]: writes IN
// with every pose and point perturbed (Gaussian, seeded) to OUT (binary), as
// the start of a bundle adjustment benchmark (scripts/bench_ba.sh).
#include <cstdlib>
#include <filesystem>
#include <iostream>

#include "colmap_ext/model_io.h"
#include "mapper/io/sparse_model_conversion.h"
#include "tests/sfm/synthetic_scene.h"

int main(int argc, char** argv) {
  if (argc < 6) {
    std::cerr << "usage: perturb_model IN OUT ROTATION_DEG TRANSLATION_M POINT_M [SEED]\n";
    return 1;
  }
  try {
    const deepaat::Reconstruction model = deepaat::ReadReconstruction(argv[1]);
    deepaat::Reconstruction perturbed = deepaat::test::PerturbModel(
        model, std::atof(argv[3]), std::atof(argv[4]), std::atof(argv[5]),
        argc > 6 ? std::strtoull(argv[6], nullptr, 10) : 1);
    perturbed.UpdatePointErrors();
    std::filesystem::create_directories(argv[2]);
    deepaat::WriteModel(deepaat::ToSparseModel(perturbed), argv[2], deepaat::ModelFormat::kBinary);
    std::cout << "perturbed " << perturbed.images.size() << " images, " << perturbed.points3D.size()
              << " points: mean reprojection error " << perturbed.MeanReprojectionError()
              << " px\n";
  } catch (const std::exception& error) {
    std::cerr << "error: " << error.what() << "\n";
    return 1;
  }
  return 0;
}
