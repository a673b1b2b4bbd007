#include "mapper/sfm/loss_function.h"

#include <algorithm>
#include <cctype>

#include "colmap_ext/util/error.h"

namespace deepaat {

LossFunctionType LossFunctionTypeFromName(const std::string& name) {
  std::string lower = name;
  std::transform(lower.begin(), lower.end(), lower.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (lower == "trivial") return LossFunctionType::kTrivial;
  if (lower == "huber") return LossFunctionType::kHuber;
  if (lower == "cauchy") return LossFunctionType::kCauchy;
  if (lower == "soft_l1") return LossFunctionType::kSoftL1;
  throw Error("unknown loss function '" + name + "' (trivial, huber, cauchy, soft_l1)");
}

std::unique_ptr<ceres::LossFunction> MakeLossFunction(LossFunctionType type, double scale) {
  switch (type) {
    case LossFunctionType::kTrivial:
      return nullptr;
    case LossFunctionType::kHuber:
      return std::make_unique<ceres::HuberLoss>(scale);
    case LossFunctionType::kCauchy:
      return std::make_unique<ceres::CauchyLoss>(scale);
    case LossFunctionType::kSoftL1:
      return std::make_unique<ceres::SoftLOneLoss>(scale);
  }
  return nullptr;
}

void EvaluateLoss(const ceres::LossFunction* loss, double s, double rho[3]) {
  if (loss != nullptr) {
    loss->Evaluate(s, rho);
    return;
  }
  rho[0] = s;
  rho[1] = 1.0;
  rho[2] = 0.0;
}

}  // namespace deepaat
