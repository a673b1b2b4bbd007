#include "network/blas_threads.h"

#include <dlfcn.h>

namespace deepaat {

void UseSingleThreadedBlas() {
  // Looked up at run time: the BLAS behind libblas.so.3 is the machine's
  // choice (Debian alternatives), not a link-time dependency.
  using SetBlasThreads = void (*)(int);
  static const auto set_blas_threads =
      reinterpret_cast<SetBlasThreads>(dlsym(RTLD_DEFAULT, "openblas_set_num_threads"));
  if (set_blas_threads != nullptr) set_blas_threads(1);
}

}  // namespace deepaat
