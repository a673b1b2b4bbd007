#pragma once
// A PNG a user can look at: shaded terrain and buildings seen from above,
// the flight lines with capture positions, and image footprints.
#include <string>

#include "mapper/sim/survey.h"

namespace deepaat::sim {

// Writes the picture (longest side `max_size_px`); throws deepaat::Error if
// the file cannot be written.
void WriteFlightPlanImage(const SimulatedSurvey& survey, const std::string& path,
                          int max_size_px = 1000);

}  // namespace deepaat::sim
