#include "mapper/sim/domain_randomization.h"

#include <algorithm>
#include <array>
#include <cmath>

#include "colmap_ext/util/error.h"
#include "mapper/sim/random.h"

namespace deepaat::sim {
namespace {

struct SensorShape {
  int width, height;
};
constexpr std::array<SensorShape, 5> kSensors = {
    {{4000, 3000}, {5472, 3648}, {2560, 1440}, {1600, 1200}, {800, 600}}};

void CheckRange(const Range& range, double lo, double hi, const std::string& name) {
  if (!(range.min <= range.max && range.min >= lo && range.max <= hi)) {
    throw Error("domain randomisation: range " + name + " must satisfy " + std::to_string(lo) +
                " <= min <= max <= " + std::to_string(hi));
  }
}

void CheckProbability(double p, const std::string& name) {
  if (!(p >= 0 && p <= 1)) throw Error("domain randomisation: " + name + " must be in [0, 1]");
}

class Draw {
 public:
  explicit Draw(uint64_t seed) : rng_(MakeRng(seed, RngStream::kRandomization)) {}
  double operator()(const Range& range) { return Uniform(rng_, range.min, range.max); }
  int Integer(const Range& range) { return static_cast<int>(std::lround((*this)(range))); }
  bool Chance(double p) { return Bernoulli(rng_, p); }
  size_t Index(size_t n) { return std::uniform_int_distribution<size_t>(0, n - 1)(rng_); }

 private:
  std::mt19937_64 rng_;
};

void DrawFlight(const DomainRandomizationOptions& r, Draw& draw, FlightOptions* flight) {
  const double mode = draw(Range{0, 1});
  flight->mixed_camera_heading = mode < r.mixed_heading_probability;
  flight->fixed_camera_heading = !flight->mixed_camera_heading &&
                                 mode < r.mixed_heading_probability + r.held_heading_probability;
  flight->heading_deg = draw(r.heading_deg);
  flight->altitude_agl_m = draw(r.altitude_agl_m);
  flight->forward_overlap = draw(r.forward_overlap);
  flight->side_overlap = draw(r.side_overlap);
  flight->roll_pitch_jitter_deg = draw(r.roll_pitch_jitter_deg);
  flight->yaw_jitter_deg = draw(r.yaw_jitter_deg);
  flight->oblique_angle_deg = draw.Chance(r.oblique_probability) ? draw(r.oblique_angle_deg) : 0.0;
  flight->crossing_grid = draw.Chance(r.crossing_grid_probability);
}

void DrawCamera(const DomainRandomizationOptions& r, Draw& draw, CameraOptions* camera) {
  const SensorShape sensor = kSensors[draw.Index(kSensors.size())];
  const int longest = std::max(sensor.width, sensor.height);
  const double scale =
      r.max_image_size > 0 && longest > r.max_image_size ? double(r.max_image_size) / longest : 1.0;
  camera->width = static_cast<int>(std::lround(sensor.width * scale));
  camera->height = static_cast<int>(std::lround(sensor.height * scale));
  const double fov = draw(r.horizontal_fov_deg) * M_PI / 180;
  camera->focal_length_px = 0.5 * camera->width / std::tan(0.5 * fov);
  camera->radial_k = draw(r.radial_k);
}

void DrawGps(const DomainRandomizationOptions& r, Draw& draw, int num_images, GpsOptions* gps) {
  gps->rtk = draw.Chance(r.rtk_probability);
  gps->bias_horizontal_m = draw(r.gps_bias_horizontal_m);
  gps->bias_vertical_m = draw(r.gps_bias_vertical_m);
  const double noise = draw(r.gps_noise_fraction);
  gps->noise_horizontal_m = noise * gps->bias_horizontal_m;
  gps->noise_vertical_m = noise * gps->bias_vertical_m;
  gps->start_offset_images = 0;
  if (draw.Chance(r.start_offset_probability)) {
    gps->start_offset_images = std::min(num_images / 4, draw.Integer(r.start_offset_images));
    gps->start_offset_m = draw(r.start_offset_m);
  }
  gps->spike_fraction = 0.0;
  if (draw.Chance(r.spike_probability)) {
    gps->spike_fraction = draw(r.spike_fraction);
    gps->spike_m = draw(r.spike_m);
  }
}

}  // namespace

void DomainRandomizationOptions::Validate() const {
  CheckRange(num_images, 2, 1e6, "num_images");
  CheckProbability(held_heading_probability, "held_heading_probability");
  CheckProbability(mixed_heading_probability, "mixed_heading_probability");
  CheckProbability(held_heading_probability + mixed_heading_probability,
                   "held_heading_probability + mixed_heading_probability");
  CheckRange(heading_deg, -360, 720, "heading_deg");
  CheckRange(altitude_agl_m, 10, 1e4, "altitude_agl_m");
  CheckRange(horizontal_fov_deg, 1, 170, "horizontal_fov_deg");
  CheckRange(radial_k, -0.199, 0.199, "radial_k");
  if (max_image_size != 0 && max_image_size < 100) {
    throw Error("domain randomisation: max_image_size must be 0 (the drawn sensor's) or >= 100");
  }
  CheckRange(roll_pitch_jitter_deg, 0, 90, "roll_pitch_jitter_deg");
  CheckRange(yaw_jitter_deg, 0, 180, "yaw_jitter_deg");
  CheckProbability(oblique_probability, "oblique_probability");
  CheckRange(oblique_angle_deg, 0, 60, "oblique_angle_deg");
  CheckProbability(crossing_grid_probability, "crossing_grid_probability");
  CheckRange(hill_height_m, 0, 1e4, "hill_height_m");
  CheckRange(hill_width_m, 1e-3, 1e5, "hill_width_m");
  CheckRange(building_density_per_ha, 0, 1e3, "building_density_per_ha");
  CheckRange(forward_overlap, 0, 0.979, "forward_overlap");
  CheckRange(side_overlap, 0, 0.979, "side_overlap");
  CheckProbability(rtk_probability, "rtk_probability");
  CheckRange(gps_bias_horizontal_m, 0, 1e4, "gps_bias_horizontal_m");
  CheckRange(gps_bias_vertical_m, 0, 1e4, "gps_bias_vertical_m");
  CheckRange(gps_noise_fraction, 0, 100, "gps_noise_fraction");
  CheckProbability(start_offset_probability, "start_offset_probability");
  CheckRange(start_offset_images, 0, 1e6, "start_offset_images");
  CheckRange(start_offset_m, 0, 1e5, "start_offset_m");
  CheckProbability(spike_probability, "spike_probability");
  CheckRange(spike_fraction, 0, 1, "spike_fraction");
  CheckRange(spike_m, 0, 1e5, "spike_m");
  CheckRange(num_keypoints, 10, 1e6, "num_keypoints");
  CheckRange(keypoint_noise_px, 0, 100, "keypoint_noise_px");
  CheckRange(outlier_ratio, 0, 0.899, "outlier_ratio");
}

SimulationOptions RandomizeSimulation(const SimulationOptions& base,
                                      const DomainRandomizationOptions& ranges, uint64_t seed) {
  ranges.Validate();
  SimulationOptions options = base;
  options.seed = seed;
  Draw draw(seed);
  options.num_images = draw.Integer(ranges.num_images);
  DrawFlight(ranges, draw, &options.flight);
  DrawCamera(ranges, draw, &options.camera);
  options.terrain.hill_height_m = draw(ranges.hill_height_m);
  options.terrain.hill_width_m = draw(ranges.hill_width_m);
  options.terrain.building_density_per_ha = draw(ranges.building_density_per_ha);
  DrawGps(ranges, draw, options.num_images, &options.gps);
  options.features.num_keypoints = draw.Integer(ranges.num_keypoints);
  options.features.keypoint_noise_px = draw(ranges.keypoint_noise_px);
  options.matching.outlier_ratio = draw(ranges.outlier_ratio);
  options.Validate();
  return options;
}

std::string HeadingMode(const FlightOptions& flight) {
  if (flight.mixed_camera_heading) return "mixed";
  return flight.fixed_camera_heading ? "held" : "follow";
}

}  // namespace deepaat::sim
