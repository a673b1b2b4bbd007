#pragma once
// Shared surveys for the simulator tests (simulated once per test binary).
#include "mapper/sim/survey.h"

namespace deepaat::test {

// The default 60-image survey (seed 7).
inline const sim::SimulatedSurvey& DefaultSurvey() {
  static const sim::SimulatedSurvey survey = [] {
    SimulationOptions options;
    options.seed = 7;
    return sim::SimulateSurvey(options);
  }();
  return survey;
}

// A small quick survey for writing and determinism tests.
inline SimulationOptions SmallSurveyOptions(uint64_t seed) {
  SimulationOptions options;
  options.num_images = 16;
  options.seed = seed;
  options.features.num_keypoints = 600;
  return options;
}

}  // namespace deepaat::test
