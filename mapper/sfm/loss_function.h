#pragma once
// Robust losses on the pixel reprojection error: Ceres' loss functions, by
// name, for the bundle adjustment's problem and the single-point refinement
// (triangulation.h), which evaluates them itself.
#include <ceres/loss_function.h>

#include <memory>
#include <string>

namespace deepaat {

enum class LossFunctionType { kTrivial, kHuber, kCauchy, kSoftL1 };
// "trivial", "huber", "cauchy", "soft_l1" (case-insensitive); deepaat::Error otherwise.
LossFunctionType LossFunctionTypeFromName(const std::string& name);

// Ceres' loss of that type at `scale` px; nullptr for kTrivial (plain
// squares, as Ceres takes a null loss).
std::unique_ptr<ceres::LossFunction> MakeLossFunction(LossFunctionType type, double scale);

// rho(s), rho'(s), rho''(s) of a squared residual norm s, Ceres'
// convention; a null loss is plain squares.
void EvaluateLoss(const ceres::LossFunction* loss, double s, double rho[3]);

}  // namespace deepaat
