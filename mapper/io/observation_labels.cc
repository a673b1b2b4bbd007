#include "mapper/io/observation_labels.h"

#include <fstream>
#include <sstream>

#include "colmap_ext/util/error.h"

namespace deepaat {

std::vector<ObservationLabel> ReadObservationLabels(const std::string& path) {
  std::ifstream file(path);
  if (!file) throw Error("cannot open labels file " + path);
  std::vector<ObservationLabel> labels;
  std::string line;
  size_t line_number = 0;
  while (std::getline(file, line)) {
    ++line_number;
    const size_t first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    std::istringstream stream(line);
    long long image_id, point2D_idx, inlier;
    std::string rest;
    if (!(stream >> image_id >> point2D_idx >> inlier) || (stream >> rest) || image_id < 0 ||
        point2D_idx < 0 || (inlier != 0 && inlier != 1)) {
      throw Error(path + ":" + std::to_string(line_number) +
                  ": expected 'image_id keypoint_index inlier(0|1)', got '" + line + "'");
    }
    labels.push_back(
        {static_cast<uint32_t>(image_id), static_cast<uint32_t>(point2D_idx), inlier == 1});
  }
  return labels;
}

}  // namespace deepaat
