#include "io/blas.h"

#include <dlfcn.h>

#include <cstdlib>
#include <cstring>

namespace shimmy::io {

namespace {
/// Whether `before_blas_starts` set OPENBLAS_NUM_THREADS (it is then unset again for the
/// processes the stage starts, such as the plot script).
bool set_thread_count = false;

/// OpenBLAS's pthread build starts its worker threads in its own constructor (gotoblas_init,
/// of the default priority), one per core beyond the first, unless OPENBLAS_NUM_THREADS
/// says one: on this machine each thread costs its stack, a heap arena's first pages and
/// the wake-ups that join it, 1.4 ms of every stage's 9.5 ms start. A constructor of a
/// higher priority runs before every default one of the executable, so it sets the
/// variable first (where the user has not set it); `single_threaded_blas` unsets it.
__attribute__((constructor(101))) void before_blas_starts() {
  if (std::getenv("OPENBLAS_NUM_THREADS") == nullptr) set_thread_count = setenv("OPENBLAS_NUM_THREADS", "1", 0) == 0;
}

/// One thread for the OpenBLAS whose symbols `handle` finds (nothing if it finds none).
void single_threaded(void* handle) {
  using SetThreads = void (*)(int);
  auto* set = reinterpret_cast<SetThreads>(dlsym(handle, "openblas_set_num_threads"));
  if (set == nullptr) return;  // not OpenBLAS
  set(1);
  // The pthread build starts its worker threads when it is loaded, one per core beyond the
  // first, and one thread for the calls does not stop them: idle, they spin on sched_yield
  // for about a tenth of a second, on the core the stage's own second thread needs (a tenth
  // of the CPU time of shimmy-analyse's map on the nose gear). Its shutdown joins them (the
  // library calls it at fork and at exit); calls on one thread never start them again.
  using Shutdown = int (*)();
  if (auto* shutdown = reinterpret_cast<Shutdown>(dlsym(handle, "blas_thread_shutdown_"))) shutdown();
}
}  // namespace

void restore_blas_environment() {
  if (set_thread_count) {
    unsetenv("OPENBLAS_NUM_THREADS");
    set_thread_count = false;
  }
}

void single_threaded_blas() {
  restore_blas_environment();
  // The stages' own OpenBLAS, linked from its archive (the executable exports these two
  // symbols), and the shared library where a dependency loaded it as well (Gmsh, in
  // shimmy-mesh): a second copy, with threads of its own.
  single_threaded(RTLD_DEFAULT);
  if (void* shared = dlopen("libopenblas.so.0", RTLD_LAZY | RTLD_NOLOAD)) {
    single_threaded(shared);
    dlclose(shared);
  }
}

const char* blas_configuration() {
  using Config = char* (*)();
  auto* config = reinterpret_cast<Config>(dlsym(RTLD_DEFAULT, "openblas_get_config"));
  const char* text = config ? config() : nullptr;
  return text ? text : "";
}

bool blas_is_thread_safe() { return std::strstr(blas_configuration(), "SINGLE_THREADED") == nullptr; }

}  // namespace shimmy::io
