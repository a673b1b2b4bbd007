#pragma once
// Lawnmower flight plans: strips, capture positions and times, and the
// true camera poses flown along them (attitude and position jitter).
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <random>
#include <vector>

#include "mapper/sim/simulation_options.h"

namespace deepaat::sim {

struct PlannedImage {
  Eigen::Vector2d xy = Eigen::Vector2d::Zero();         // nominal (east, north)
  Eigen::Vector2d forward = Eigen::Vector2d::UnitY();   // flight direction
  Eigen::Vector2d image_up = Eigen::Vector2d::UnitY();  // where the image top points
  int grid = 0;                                         // 0, or 1 for the crossing grid
  int strip = 0;                                        // strip index within all strips flown
  int flight = 0;                                       // battery / GPS session
  double time_s = 0.0;
};

struct FlightGeometry {
  double footprint_across_m = 0.0;  // nadir footprint at the nominal altitude
  double footprint_along_m = 0.0;
  double base_m = 0.0;           // distance between exposures along a strip
  double strip_spacing_m = 0.0;  // distance between strips
};

// The image's long side lies across the strip.
FlightGeometry ComputeFlightGeometry(const SimulationOptions& options);

std::vector<PlannedImage> PlanFlight(const SimulationOptions& options);

// Ground area the survey sees: camera positions plus the largest footprint.
Eigen::AlignedBox2d SurveyExtent(const std::vector<PlannedImage>& plan,
                                 const SimulationOptions& options);

struct CameraPose {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();  // world -> camera
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  Eigen::Vector3d Center() const { return -R.transpose() * t; }
};

// Nadir (or tilted towards `image_up`) camera looking down, image top = `image_up`.
Eigen::Matrix3d NominalRotation(const Eigen::Vector2d& image_up, double oblique_angle_rad);

// True poses: nominal position at `altitude_z` (ENU up) plus jitter.
std::vector<CameraPose> FlyPlan(const std::vector<PlannedImage>& plan, const FlightOptions& options,
                                double altitude_z, std::mt19937_64& rng);

}  // namespace deepaat::sim
