// Domain randomisation (mapper/sim/domain_randomization.h): over many seeds
// every drawn value stays in its range and comes near both ends, every
// heading mode, sensor and outlier kind occurs at about its probability,
// each draw is a valid SimulationOptions, the same seed gives the same
// options; the mixed heading mode flies strips of both kinds; a randomised
// survey simulates.
#include "mapper/sim/domain_randomization.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <map>
#include <set>

#include "colmap_ext/util/error.h"
#include "mapper/sim/flight_plan.h"
#include "mapper/sim/simulation_options_io.h"
#include "mapper/sim/survey.h"

namespace deepaat {
namespace {

using sim::DomainRandomizationOptions;
using sim::Range;

constexpr int kSeeds = 600;

std::vector<SimulationOptions> DrawMany() {
  std::vector<SimulationOptions> drawn;
  for (int seed = 1; seed <= kSeeds; ++seed) {
    drawn.push_back(
        sim::RandomizeSimulation(SimulationOptions(), DomainRandomizationOptions(), seed));
  }
  return drawn;
}

// Every value of `field` over the draws where it applies lies in `range`
// and reaches within 5 % of the span of both ends.
void ExpectCovers(const std::vector<SimulationOptions>& drawn, const Range& range,
                  const std::string& name,
                  const std::function<double(const SimulationOptions&)>& field,
                  const std::function<bool(const SimulationOptions&)>& applies = nullptr) {
  SCOPED_TRACE(name);
  double lo = INFINITY, hi = -INFINITY;
  int count = 0;
  for (const SimulationOptions& options : drawn) {
    if (applies && !applies(options)) continue;
    const double value = field(options);
    ++count;
    lo = std::min(lo, value);
    hi = std::max(hi, value);
  }
  ASSERT_GT(count, 30);
  const double tolerance = 1e-9 + 0.05 * (range.max - range.min);
  EXPECT_GE(lo, range.min - 1e-9);
  EXPECT_LE(hi, range.max + 1e-9);
  EXPECT_LE(lo, range.min + tolerance);
  EXPECT_GE(hi, range.max - tolerance);
}

// The share of draws where `predicate` holds is within 0.06 of p.
void ExpectShare(const std::vector<SimulationOptions>& drawn, double p, const std::string& name,
                 const std::function<bool(const SimulationOptions&)>& predicate) {
  int count = 0;
  for (const SimulationOptions& options : drawn) count += predicate(options);
  EXPECT_NEAR(static_cast<double>(count) / drawn.size(), p, 0.06) << name;
}

TEST(DomainRandomization, DrawsCoverEveryRange) {
  const DomainRandomizationOptions r;
  const std::vector<SimulationOptions> drawn = DrawMany();
  ExpectCovers(drawn, r.num_images, "num_images", [](auto& o) { return o.num_images; });
  ExpectCovers(drawn, r.heading_deg, "heading", [](auto& o) { return o.flight.heading_deg; });
  ExpectCovers(drawn, r.altitude_agl_m, "altitude",
               [](auto& o) { return o.flight.altitude_agl_m; });
  ExpectCovers(drawn, r.horizontal_fov_deg, "field of view", [](auto& o) {
    return 2 * std::atan(0.5 * o.camera.width / o.camera.focal_length_px) * 180 / M_PI;
  });
  ExpectCovers(drawn, r.radial_k, "radial_k", [](auto& o) { return o.camera.radial_k; });
  ExpectCovers(drawn, r.roll_pitch_jitter_deg, "tilt jitter",
               [](auto& o) { return o.flight.roll_pitch_jitter_deg; });
  ExpectCovers(drawn, r.yaw_jitter_deg, "yaw jitter",
               [](auto& o) { return o.flight.yaw_jitter_deg; });
  ExpectCovers(
      drawn, r.oblique_angle_deg, "oblique", [](auto& o) { return o.flight.oblique_angle_deg; },
      [](auto& o) { return o.flight.oblique_angle_deg > 0; });
  ExpectCovers(drawn, r.hill_height_m, "hills", [](auto& o) { return o.terrain.hill_height_m; });
  ExpectCovers(drawn, r.hill_width_m, "hill width", [](auto& o) { return o.terrain.hill_width_m; });
  ExpectCovers(drawn, r.building_density_per_ha, "buildings",
               [](auto& o) { return o.terrain.building_density_per_ha; });
  ExpectCovers(drawn, r.forward_overlap, "forward overlap",
               [](auto& o) { return o.flight.forward_overlap; });
  ExpectCovers(drawn, r.side_overlap, "side overlap",
               [](auto& o) { return o.flight.side_overlap; });
  ExpectCovers(drawn, r.gps_bias_horizontal_m, "GPS bias h",
               [](auto& o) { return o.gps.bias_horizontal_m; });
  ExpectCovers(drawn, r.gps_bias_vertical_m, "GPS bias v",
               [](auto& o) { return o.gps.bias_vertical_m; });
  ExpectCovers(drawn, r.gps_noise_fraction, "GPS noise / bias",
               [](auto& o) { return o.gps.noise_horizontal_m / o.gps.bias_horizontal_m; });
  ExpectCovers(
      drawn, r.start_offset_m, "start offset", [](auto& o) { return o.gps.start_offset_m; },
      [](auto& o) { return o.gps.start_offset_images > 0; });
  ExpectCovers(
      drawn, r.start_offset_images, "start offset images",
      [](auto& o) { return o.gps.start_offset_images; },
      [](auto& o) { return o.gps.start_offset_images > 0; });
  ExpectCovers(
      drawn, r.spike_fraction, "spike fraction", [](auto& o) { return o.gps.spike_fraction; },
      [](auto& o) { return o.gps.spike_fraction > 0; });
  ExpectCovers(
      drawn, r.spike_m, "spike", [](auto& o) { return o.gps.spike_m; },
      [](auto& o) { return o.gps.spike_fraction > 0; });
  ExpectCovers(drawn, r.num_keypoints, "keypoints",
               [](auto& o) { return o.features.num_keypoints; });
  ExpectCovers(drawn, r.keypoint_noise_px, "keypoint noise",
               [](auto& o) { return o.features.keypoint_noise_px; });
  ExpectCovers(drawn, r.outlier_ratio, "match outliers",
               [](auto& o) { return o.matching.outlier_ratio; });

  ExpectShare(drawn, r.held_heading_probability, "held heading",
              [](auto& o) { return sim::HeadingMode(o.flight) == "held"; });
  ExpectShare(drawn, r.mixed_heading_probability, "mixed heading",
              [](auto& o) { return sim::HeadingMode(o.flight) == "mixed"; });
  ExpectShare(drawn, 1 - r.held_heading_probability - r.mixed_heading_probability, "follow",
              [](auto& o) { return sim::HeadingMode(o.flight) == "follow"; });
  ExpectShare(drawn, r.oblique_probability, "oblique",
              [](auto& o) { return o.flight.oblique_angle_deg > 0; });
  ExpectShare(drawn, r.crossing_grid_probability, "crossing",
              [](auto& o) { return o.flight.crossing_grid; });
  ExpectShare(drawn, r.rtk_probability, "rtk", [](auto& o) { return o.gps.rtk; });
  ExpectShare(drawn, r.start_offset_probability, "start offset",
              [](auto& o) { return o.gps.start_offset_images > 0; });
  ExpectShare(drawn, r.spike_probability, "spikes",
              [](auto& o) { return o.gps.spike_fraction > 0; });
  std::map<std::pair<int, int>, int> sensors;
  for (const SimulationOptions& o : drawn) ++sensors[{o.camera.width, o.camera.height}];
  EXPECT_EQ(sensors.size(), 5u);
  for (const auto& [sensor, count] : sensors) EXPECT_GT(count, kSeeds / 10) << sensor.first;
  for (const SimulationOptions& o : drawn) {
    EXPECT_LE(o.gps.start_offset_images, o.num_images / 4);
  }
}

TEST(DomainRandomization, SameSeedSameOptionsAndTheBaseKeepsTheRest) {
  SimulationOptions base;
  base.num_threads = 1;
  base.gps.origin_latitude_deg = -33.9;
  const DomainRandomizationOptions ranges;
  const std::string a = SimulationOptionsToJson(sim::RandomizeSimulation(base, ranges, 42));
  EXPECT_EQ(a, SimulationOptionsToJson(sim::RandomizeSimulation(base, ranges, 42)));
  EXPECT_NE(a, SimulationOptionsToJson(sim::RandomizeSimulation(base, ranges, 43)));
  const SimulationOptions drawn = sim::RandomizeSimulation(base, ranges, 42);
  EXPECT_EQ(drawn.seed, 42u);
  EXPECT_EQ(drawn.num_threads, 1);
  EXPECT_EQ(drawn.gps.origin_latitude_deg, -33.9);
  // A narrowed range is honoured.
  DomainRandomizationOptions narrow;
  narrow.num_images = {50, 50};
  narrow.altitude_agl_m = {77, 77};
  const SimulationOptions fixed = sim::RandomizeSimulation(base, narrow, 5);
  EXPECT_EQ(fixed.num_images, 50);
  EXPECT_EQ(fixed.flight.altitude_agl_m, 77);
}

// A capped image size scales the drawn sensor down and keeps its shape and
// field of view; the rest of the draw is the uncapped one's.
TEST(DomainRandomization, CappedImageSizeKeepsTheFieldOfViewAndTheRestOfTheDraw) {
  DomainRandomizationOptions capped;
  capped.max_image_size = 1200;
  int num_scaled = 0;
  for (uint64_t seed = 1; seed <= 60; ++seed) {
    const SimulationOptions full = sim::RandomizeSimulation(SimulationOptions(), {}, seed);
    const SimulationOptions small = sim::RandomizeSimulation(SimulationOptions(), capped, seed);
    EXPECT_LE(std::max(small.camera.width, small.camera.height), 1200) << seed;
    const double fov_full = std::atan(0.5 * full.camera.width / full.camera.focal_length_px);
    const double fov_small = std::atan(0.5 * small.camera.width / small.camera.focal_length_px);
    EXPECT_NEAR(fov_small, fov_full, 1e-12) << seed;
    EXPECT_NEAR(double(small.camera.width) / small.camera.height,
                double(full.camera.width) / full.camera.height, 2e-3)
        << seed;
    num_scaled += small.camera.width < full.camera.width;
    if (full.camera.width <= 1200) {
      EXPECT_EQ(small.camera.width, full.camera.width) << seed;
    }
    SimulationOptions same = small;
    same.camera = full.camera;
    EXPECT_EQ(SimulationOptionsToJson(same), SimulationOptionsToJson(full)) << seed;
  }
  EXPECT_GT(num_scaled, 20);
  capped.max_image_size = 50;
  EXPECT_THROW(sim::RandomizeSimulation(SimulationOptions(), capped, 1), Error);
}

TEST(DomainRandomization, BadRangeIsNamed) {
  DomainRandomizationOptions ranges;
  ranges.side_overlap = {0.8, 0.5};
  try {
    sim::RandomizeSimulation(SimulationOptions(), ranges, 1);
    FAIL() << "no error for an empty range";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find("side_overlap"), std::string::npos) << error.what();
  }
  ranges = DomainRandomizationOptions();
  ranges.held_heading_probability = 0.8;
  ranges.mixed_heading_probability = 0.5;
  EXPECT_THROW(sim::RandomizeSimulation(SimulationOptions(), ranges, 1), Error);
}

// Strips whose image top is the flight direction (follow) and strips whose
// image top is the grid's heading while flying back (held).
std::pair<int, int> FollowAndHeldReturnStrips(const std::vector<sim::PlannedImage>& plan) {
  std::set<int> follow, held;
  for (const sim::PlannedImage& image : plan) {
    const bool along_flight = (image.image_up - image.forward).norm() < 1e-9;
    if (image.strip % 2 == 1) (along_flight ? follow : held).insert(image.strip);
  }
  return {static_cast<int>(follow.size()), static_cast<int>(held.size())};
}

TEST(DomainRandomization, MixedHeadingFliesStripsOfBothKinds) {
  SimulationOptions options;
  options.num_images = 400;
  options.flight.num_strips = 20;
  options.flight.mixed_camera_heading = true;
  const auto [follow, held] = FollowAndHeldReturnStrips(sim::PlanFlight(options));
  std::printf("mixed heading: of 10 return strips %d follow the drone, %d held\n", follow, held);
  EXPECT_GE(follow, 2);
  EXPECT_GE(held, 2);
  options.flight.mixed_camera_heading = false;
  EXPECT_EQ(FollowAndHeldReturnStrips(sim::PlanFlight(options)).second, 0);
  options.flight.fixed_camera_heading = true;
  EXPECT_EQ(FollowAndHeldReturnStrips(sim::PlanFlight(options)).first, 0);
}

TEST(DomainRandomization, RandomisedSurveysSimulate) {
  DomainRandomizationOptions ranges;
  ranges.num_images = {24, 24};
  ranges.num_keypoints = {300, 500};
  for (const uint64_t seed : {11, 12, 13}) {
    const SimulationOptions options = sim::RandomizeSimulation(SimulationOptions(), ranges, seed);
    const sim::SimulatedSurvey survey = sim::SimulateSurvey(options);
    EXPECT_EQ(survey.images.size(), 24u) << seed;
    EXPECT_GT(survey.pairs.size(), 20u) << seed;
  }
}

}  // namespace
}  // namespace deepaat
