#pragma once
// GPS error of the positions written as priors: per-flight bias plus a
// first-order Gauss-Markov error in capture time (single-point positioning),
// or white centimetre noise (RTK).
#include <Eigen/Core>
#include <random>
#include <string>
#include <vector>

#include "mapper/sim/simulation_options.h"

namespace deepaat::sim {

// Returns the measured positions (ENU) for true centres captured at
// `times_s` during flights `flights` (a new flight restarts the receiver).
std::vector<Eigen::Vector3d> SimulateGps(const std::vector<Eigen::Vector3d>& true_centers,
                                         const std::vector<double>& times_s,
                                         const std::vector<int>& flights, const GpsOptions& options,
                                         std::mt19937_64& rng);

enum class GpsOutlierKind { kNone, kStartOffset, kSpike };
const char* GpsOutlierKindName(GpsOutlierKind kind);  // "none", "start", "spike"

struct GpsOutlierOffset {
  GpsOutlierKind kind = GpsOutlierKind::kNone;
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();  // added to the measured position
};

// Per image (capture order) the outlier offset that GpsOptions'
// start_offset_* and spike_* ask for; kNone for the others. Drawn from its
// own stream, so the outliers change no other part of a survey but the
// pairs the spatial matcher picks from the moved positions.
std::vector<GpsOutlierOffset> SimulateGpsOutliers(size_t num_images, const GpsOptions& options,
                                                  std::mt19937_64& rng);

}  // namespace deepaat::sim
