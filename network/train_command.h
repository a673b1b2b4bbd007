#pragma once
// The commands in the torch module (argc/argv start at the command name):
// `deepaat train` and `deepaat convert_weights`.
namespace deepaat {

int RunTrainCommand(int argc, char** argv);
int RunConvertWeightsCommand(int argc, char** argv);

}  // namespace deepaat
