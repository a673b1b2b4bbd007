#pragma once
// The photo side of `deepaat simulate --Render.images 1`, written into the
// survey's folder:
//   images/NAME.JPG     rendered photos with drone EXIF (GPS from the noisy GPS)
//   depth/NAME.tiff     float32 camera depth (with --Render.write_depth 1)
//   reference/          the truth as a COLMAP model: true camera and poses, no points
//   exif_gps.txt        NAME latitude longitude altitude, as written into the EXIF
//   simulation.json     the options, from which `deepaat label` rebuilds the world
#include <string>

#include "colmap_ext/model.h"
#include "mapper/sim/survey.h"

namespace deepaat::sim {

// The true camera and poses (ENU) of the rendered photos; no points.
SparseModel BuildPhotoReferenceModel(const SimulatedSurvey& survey);

// Writes the files above into the existing folder `dir`; progress lines
// when survey.options.verbose. Throws deepaat::Error.
void WriteRenderedSurvey(const SimulatedSurvey& survey, const std::string& dir);

}  // namespace deepaat::sim
