#pragma once
// The threads of the libtorch passes (training, torch_inference.h): torch's
// intra-op pool, and the system BLAS under it.

namespace deepaat {

// torch's intra-op pool gets num_threads for the calling thread (OpenMP
// keeps the count per thread, so concurrent callers each get theirs), BLAS
// one (blas_threads.h).
void SetTorchThreads(int num_threads);

}  // namespace deepaat
