#pragma once
// Domain randomisation of simulated surveys (issue 20): one seed draws a
// whole SimulationOptions from ranges, so that no training block teaches one
// heading rule, camera, height, terrain, GPS or matcher. Per block:
//   heading mode (camera turns with the drone / gimbal holds the heading /
//   each strip either), flight direction, altitude, field of view, sensor
//   shape and radial distortion, attitude jitter and oblique views,
//   crossing grids, terrain relief and buildings, overlaps, GPS (common
//   bias, Gauss-Markov noise, RTK, an unsettled start, multipath spikes),
//   keypoint density and noise, match outliers, number of images.
// Cluster sizes (30-400) are drawn per training sample (`deepaat train
// --min_images 30 --max_images 400`), from blocks of up to num_images.max.
//
//   SimulationOptions options = sim::RandomizeSimulation(base, {}, seed);
//   `deepaat simulate --Sim.randomize 1 --seed N --output_path DIR`
#include <cstdint>
#include <string>

#include "mapper/sim/simulation_options.h"

namespace deepaat::sim {

// A closed interval, drawn uniformly.
struct Range {
  double min = 0.0;
  double max = 0.0;
};

struct DomainRandomizationOptions {
  Range num_images{80, 400};
  // Heading mode: P(gimbal holds the heading), P(each strip draws); the
  // rest of the blocks turn the camera with the drone.
  double held_heading_probability = 0.35;
  double mixed_heading_probability = 0.25;
  Range heading_deg{0, 360};  // strip direction, clockwise from north
  Range altitude_agl_m{40, 200};
  // Horizontal field of view; the sensor is one of 4:3 (4000x3000,
  // 1600x1200, 800x600), 3:2 (5472x3648) or 16:9 (2560x1440).
  Range horizontal_fov_deg{45, 95};
  Range radial_k{-0.08, 0.04};
  // Longest image side, 0 = the drawn sensor's. A larger sensor is scaled
  // down to it with its focal length (the field of view is kept): the corpus
  // downscales photos to 1600 px, and rendering and SIFT at 5472 px would
  // cost ~20x the time of a rendered block at 1200 px for the same geometry.
  int max_image_size = 0;
  Range roll_pitch_jitter_deg{0.5, 6};
  Range yaw_jitter_deg{1, 8};
  double oblique_probability = 0.3;
  Range oblique_angle_deg{5, 30};
  double crossing_grid_probability = 0.2;
  Range hill_height_m{0, 60};
  Range hill_width_m{60, 300};
  Range building_density_per_ha{0, 5};
  Range forward_overlap{0.6, 0.88};
  Range side_overlap{0.5, 0.8};
  // GPS: RTK blocks, else a common (per-flight) bias with noise of a
  // fraction of it; per-image outliers on some blocks.
  double rtk_probability = 0.1;
  Range gps_bias_horizontal_m{0.5, 5};
  Range gps_bias_vertical_m{1, 10};
  Range gps_noise_fraction{0.2, 0.8};
  double start_offset_probability = 0.2;
  Range start_offset_images{1, 8};
  Range start_offset_m{10, 80};
  double spike_probability = 0.3;
  Range spike_fraction{0.01, 0.06};
  Range spike_m{10, 100};
  Range num_keypoints{600, 2500};
  Range keypoint_noise_px{0.3, 1.2};
  Range outlier_ratio{0.05, 0.35};

  // Throws deepaat::Error naming the first range that is empty or outside
  // what SimulationOptions::Validate accepts.
  void Validate() const;
};

// `base` with every randomised field drawn from `ranges` by `seed` (the
// same seed gives the same options; base.seed is replaced by it). Fields
// not listed above (threads, origin, render settings) stay as in base.
SimulationOptions RandomizeSimulation(const SimulationOptions& base,
                                      const DomainRandomizationOptions& ranges, uint64_t seed);

// "held" / "mixed" / "follow": the heading mode of drawn options.
std::string HeadingMode(const FlightOptions& flight);

}  // namespace deepaat::sim
