// `deepaat mapper --database_path DB --image_path IMAGES --output_path OUT`:
// the drop-in replacement for `colmap mapper` (flags in COLMAP style, our
// own under --DeepAAT.*; mapper_flags.h). `deepaat predict` runs it too.
#include "mapper/cli/commands.h"
#include "mapper/cli/mapper_flags.h"

namespace deepaat {

int RunMapper(int argc, char** argv) { return RunMapperCommand(argc, argv, MapperMode::kMapper); }

}  // namespace deepaat
