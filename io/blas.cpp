#include "io/blas.h"

#include <dlfcn.h>

#include <cstring>

namespace shimmy::io {

void single_threaded_blas() {
  using SetThreads = void (*)(int);
  auto* set = reinterpret_cast<SetThreads>(dlsym(RTLD_DEFAULT, "openblas_set_num_threads"));
  if (set == nullptr) return;  // not OpenBLAS
  set(1);
  // The pthread build starts its worker threads when it is loaded, one per core beyond the
  // first, and one thread for the calls does not stop them: idle, they spin on sched_yield
  // for about a tenth of a second, on the core the stage's own second thread needs (a tenth
  // of the CPU time of shimmy-analyse's map on the nose gear). Its shutdown joins them (the
  // library calls it at fork and at exit); calls on one thread never start them again.
  using Shutdown = int (*)();
  if (auto* shutdown = reinterpret_cast<Shutdown>(dlsym(RTLD_DEFAULT, "blas_thread_shutdown_"))) shutdown();
}

const char* blas_configuration() {
  using Config = char* (*)();
  auto* config = reinterpret_cast<Config>(dlsym(RTLD_DEFAULT, "openblas_get_config"));
  const char* text = config ? config() : nullptr;
  return text ? text : "";
}

bool blas_is_thread_safe() { return std::strstr(blas_configuration(), "SINGLE_THREADED") == nullptr; }

}  // namespace shimmy::io
