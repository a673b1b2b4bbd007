#include "mapper/sim/gps_model.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "mapper/sim/random.h"

namespace deepaat::sim {

std::vector<Eigen::Vector3d> SimulateGps(const std::vector<Eigen::Vector3d>& true_centers,
                                         const std::vector<double>& times_s,
                                         const std::vector<int>& flights, const GpsOptions& options,
                                         std::mt19937_64& rng) {
  std::vector<Eigen::Vector3d> gps(true_centers.size());
  const Eigen::Vector3d bias_std(options.bias_horizontal_m, options.bias_horizontal_m,
                                 options.bias_vertical_m);
  const Eigen::Vector3d noise_std(options.noise_horizontal_m, options.noise_horizontal_m,
                                  options.noise_vertical_m);
  const Eigen::Vector3d rtk_std(options.rtk_horizontal_m, options.rtk_horizontal_m,
                                options.rtk_vertical_m);
  Eigen::Vector3d bias = Eigen::Vector3d::Zero();
  Eigen::Vector3d drift = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < true_centers.size(); ++i) {
    Eigen::Vector3d error;
    if (options.rtk) {
      for (int a = 0; a < 3; ++a) error[a] = Normal(rng, rtk_std[a]);
    } else {
      const bool restart = i == 0 || flights[i] != flights[i - 1];
      if (restart) {
        for (int a = 0; a < 3; ++a) {
          bias[a] = Normal(rng, bias_std[a]);
          drift[a] = Normal(rng, noise_std[a]);  // stationary start
        }
      } else {
        // Exact discretisation of a Gauss-Markov process with stationary std.
        const double rho = std::exp(-(times_s[i] - times_s[i - 1]) / options.correlation_time_s);
        const double innovation = std::sqrt(1.0 - rho * rho);
        for (int a = 0; a < 3; ++a)
          drift[a] = rho * drift[a] + innovation * Normal(rng, noise_std[a]);
      }
      error = bias + drift;
    }
    gps[i] = true_centers[i] + error;
  }
  return gps;
}

namespace {

Eigen::Vector3d HorizontalOffset(double length_m, std::mt19937_64& rng) {
  const double azimuth = Uniform(rng, 0.0, 2.0 * M_PI);
  return length_m * Eigen::Vector3d(std::sin(azimuth), std::cos(azimuth), 0.0);
}

}  // namespace

const char* GpsOutlierKindName(GpsOutlierKind kind) {
  switch (kind) {
    case GpsOutlierKind::kStartOffset:
      return "start";
    case GpsOutlierKind::kSpike:
      return "spike";
    case GpsOutlierKind::kNone:
      break;
  }
  return "none";
}

std::vector<GpsOutlierOffset> SimulateGpsOutliers(size_t num_images, const GpsOptions& options,
                                                  std::mt19937_64& rng) {
  std::vector<GpsOutlierOffset> outliers(num_images);
  const size_t num_start = std::min<size_t>(num_images, options.start_offset_images);
  const Eigen::Vector3d start = HorizontalOffset(options.start_offset_m, rng);
  for (size_t i = 0; i < num_start; ++i) outliers[i] = {GpsOutlierKind::kStartOffset, start};
  // Spikes on a random subset of the remaining images, exactly the fraction
  // asked for (rounded).
  std::vector<size_t> others(num_images - num_start);
  std::iota(others.begin(), others.end(), num_start);
  std::shuffle(others.begin(), others.end(), rng);
  const size_t num_spikes = std::min(
      others.size(), static_cast<size_t>(std::lround(options.spike_fraction * num_images)));
  for (size_t k = 0; k < num_spikes; ++k) {
    outliers[others[k]] = {GpsOutlierKind::kSpike, HorizontalOffset(options.spike_m, rng)};
  }
  return outliers;
}

}  // namespace deepaat::sim
