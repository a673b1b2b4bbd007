// `deepaat predict` (the flags of `deepaat mapper`): the network's raw
// result -- predicted poses and tracks triangulated from the predicted
// inliers only, no bundle adjustment -- so that the network can be judged
// alone (`deepaat evaluate --labels` scores its inlier decisions).
#include "mapper/cli/commands.h"
#include "mapper/cli/mapper_flags.h"

namespace deepaat {

int RunPredict(int argc, char** argv) { return RunMapperCommand(argc, argv, MapperMode::kPredict); }

}  // namespace deepaat
