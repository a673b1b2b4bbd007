#pragma once
// SimulationOptions as JSON (DIR/simulation.json of a rendered survey), so
// that `deepaat label` regenerates the same world from the same options.
#include <string>

#include "mapper/sim/simulation_options.h"

namespace deepaat {

std::string SimulationOptionsToJson(const SimulationOptions& options);
// Missing keys keep their defaults; throws deepaat::Error on malformed JSON.
SimulationOptions SimulationOptionsFromJson(const std::string& json);

}  // namespace deepaat
