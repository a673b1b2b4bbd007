#include "network/torch_threads.h"

#include <torch/torch.h>

#include "network/blas_threads.h"

namespace deepaat {

void SetTorchThreads(int num_threads) {
  torch::set_num_threads(num_threads);
  UseSingleThreadedBlas();
}

}  // namespace deepaat
