#pragma once
// GPS error of the positions written as priors: per-flight bias plus a
// first-order Gauss-Markov error in capture time (single-point positioning),
// or white centimetre noise (RTK).
#include <Eigen/Core>
#include <random>
#include <vector>

#include "mapper/sim/simulation_options.h"

namespace deepaat::sim {

// Returns the measured positions (ENU) for true centres captured at
// `times_s` during flights `flights` (a new flight restarts the receiver).
std::vector<Eigen::Vector3d> SimulateGps(const std::vector<Eigen::Vector3d>& true_centers,
                                         const std::vector<double>& times_s,
                                         const std::vector<int>& flights,
                                         const GpsOptions& options, std::mt19937_64& rng);

}  // namespace deepaat::sim
