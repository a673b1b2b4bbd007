#pragma once
// The system BLAS's threads (no torch: the bundle adjustment's Cholesky
// uses the same BLAS as libtorch's GEMM).
namespace deepaat {

// OpenBLAS (libtorch's GEMM, the native pass's sgemm, and the bundle
// adjustment's Cholesky when it is the system BLAS) held to one thread,
// process-wide. Its own workers spin (sched_yield) after each call and then
// compete with the callers' threads (torch's pool, the native pass's team,
// Ceres') for the same cores (docs/network.md, "Training speed"); the BA's
// solver crossovers were chosen under it. A no-op for other BLAS libraries.
void UseSingleThreadedBlas();

}  // namespace deepaat
