#pragma once
// Writes a simulated survey as `deepaat simulate` output:
//   DIR/database.db        COLMAP 3.8 database (GPS priors, keypoints, descriptors,
//                          matches, two_view_geometries)
//   DIR/reference/         ground-truth model (ENU) + origin.txt (its geodetic origin)
//   DIR/labels.txt         image_id keypoint_index inlier(0|1), per matched keypoint
//   DIR/gps.txt            image_name true_e true_n true_u gps_e gps_n gps_u
//   DIR/gps_outliers.txt   image_name start|spike offset_e offset_n offset_u, per
//                          image whose GPS was moved (GpsOptions); empty if none
//   DIR/flight_plan.png    the flight over the terrain (optional)
//   DIR/simulation.json    the options (optional; always for rendered surveys)
// Everything is written to a sibling temp folder that is renamed to DIR at
// the end, so an interrupted run leaves no half-written output.
#include <string>

#include "mapper/sim/survey.h"

namespace deepaat::sim {

struct WriteSurveyOptions {
  bool write_plot = true;
  // DIR/simulation.json: what a randomised survey drew (`--Sim.randomize`).
  bool write_options = false;
};

// Throws deepaat::Error if DIR exists and is not an empty folder.
void WriteSurvey(const SimulatedSurvey& survey, const std::string& dir,
                 const WriteSurveyOptions& options = WriteSurveyOptions());

}  // namespace deepaat::sim
