#pragma once
// `deepaat mapper` / `predict` around Mapper::Solve: reads the database,
// colours the points from the images, writes the models and the report.
#include <string>
#include <utility>
#include <vector>

#include "mapper/io/model_writer.h"
#include "mapper/pipeline/mapper.h"

namespace deepaat {

struct MapperPaths {
  std::string database_path;
  std::string image_path;   // for point colours; may be empty
  std::string output_path;  // must exist
  std::string report_path;  // JSON run report (docs/formats.md); empty: none
};

// Runs everything and writes the models; progress goes to stdout.
// `flag_values` (flag, value as JSON) go into the report's "options".
// Throws deepaat::Error on bad input before anything is written.
MapperReport RunMapperPipeline(
    const MapperOptions& options, const ModelWriterOptions& writer, const MapperPaths& paths,
    const std::vector<std::pair<std::string, std::string>>& flag_values = {});

}  // namespace deepaat
