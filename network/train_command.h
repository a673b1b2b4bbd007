#pragma once
// `deepaat train` (argc/argv start at the command name), in the torch module.
namespace deepaat {

int RunTrainCommand(int argc, char** argv);

}  // namespace deepaat
