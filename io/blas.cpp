#include "io/blas.h"

#include <dlfcn.h>

#include <cstring>

namespace shimmy::io {

void single_threaded_blas() {
  using SetThreads = void (*)(int);
  if (auto* set = reinterpret_cast<SetThreads>(dlsym(RTLD_DEFAULT, "openblas_set_num_threads"))) set(1);
}

const char* blas_configuration() {
  using Config = char* (*)();
  auto* config = reinterpret_cast<Config>(dlsym(RTLD_DEFAULT, "openblas_get_config"));
  const char* text = config ? config() : nullptr;
  return text ? text : "";
}

bool blas_is_thread_safe() { return std::strstr(blas_configuration(), "SINGLE_THREADED") == nullptr; }

}  // namespace shimmy::io
