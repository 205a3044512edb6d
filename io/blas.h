#pragma once
/// \file The BLAS library the process loaded, as the stages need it: one thread, and safe
/// to call from several threads at once.
///
/// The stages link OpenBLAS's pthread build from its static archive (libopenblas-pthread-dev;
/// cmake/ShimmyDependencies.cmake), whatever Debian's alternatives point libblas.so.3 at.
/// OpenBLAS built SINGLE_THREADED (libopenblas0-serial) is not safe under concurrent calls:
/// its level-2 kernels (zgemv inside UMFPACK's complex LU, for one) share one work buffer,
/// and two threads calling them get each other's numbers (2 of 10 runs of the nose gear's
/// sparse map differed, one failed). The pthread build locks its buffers, and set to one
/// thread it runs the same single-threaded kernels.

namespace shimmy::io {

/// One thread for OpenBLAS (openblas_set_num_threads, looked up at run time: the copy
/// linked into the stage, and a shared one that a dependency loaded; nothing for another
/// BLAS): the stages that run threads of their own do not oversubscribe the cores,
/// and every stage's timings are of one BLAS thread, as with the serial library. The
/// worker threads the pthread build started when it was loaded are joined (they would spin
/// idle for a tenth of a second on a core the stage needs).
void single_threaded_blas();

/// Unsets OPENBLAS_NUM_THREADS where this process's start set it (io/blas.cpp), for a
/// process the stage starts or becomes (`tune_malloc_for_large_arrays` re-executes it: the
/// new image's start sets it again). `single_threaded_blas` calls it.
void restore_blas_environment();

/// False for an OpenBLAS built SINGLE_THREADED (openblas_get_config); true otherwise.
[[nodiscard]] bool blas_is_thread_safe();

/// The loaded OpenBLAS's configuration string ("OpenBLAS 0.3.21 DYNAMIC_ARCH ..."), empty
/// for another BLAS.
[[nodiscard]] const char* blas_configuration();

}  // namespace shimmy::io
