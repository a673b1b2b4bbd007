// `deepaat convert_weights --input_path old.pt --output_path new.weights`:
// a weights file of format version 2 (torch archive) to version 3
// (weights_file.h). Part of the torch module: reading version 2 needs
// libtorch.
#include <CLI/CLI.hpp>
#include <cstdio>

#include "network/torch_weights.h"
#include "network/train_command.h"

namespace deepaat {

int RunConvertWeightsCommand(int argc, char** argv) {
  std::string input_path, output_path;
  CLI::App app("Converts a version-2 weights file (torch archive) to version 3", "convert_weights");
  app.add_option("--input_path", input_path, "Version-2 weights file (.pt)")->required();
  app.add_option("--output_path", output_path, "Version-3 weights file to write")->required();
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& error) {
    return app.exit(error);
  }
  WeightsMetadata metadata;
  const DeepAATModel model = LoadVersion2Weights(input_path, &metadata);
  SaveWeights(model, metadata, output_path);
  // Read back through the mapper's reader: the file is what it will see.
  const WeightsFile written = ReadWeightsFile(output_path);
  std::printf("%s: format %u, %s, train_step %lld, %zu tensors\n", output_path.c_str(),
              kWeightsFormatVersion, written.architecture.Describe().c_str(),
              static_cast<long long>(written.train_step), written.tensors.size());
  return 0;
}

}  // namespace deepaat
