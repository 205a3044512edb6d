# Warning and sanitizer flags shared by every shimmy target (via shimmy::flags).
add_library(shimmy_flags INTERFACE)
add_library(shimmy::flags ALIAS shimmy_flags)
target_compile_options(shimmy_flags INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wold-style-cast -Wcast-align
  -Woverloaded-virtual -Wdouble-promotion -Wformat=2 -Wimplicit-fallthrough)
# Unity builds (release and tests presets: batches of five units compiled as one, which
# halves the compile time of Eigen's templates instantiated in unit after unit) include
# .cpp files as if they were headers, where GCC warns of types with internal linkage.
if(CMAKE_UNITY_BUILD AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_compile_options(shimmy_flags INTERFACE "$<$<BOOL:$<TARGET_PROPERTY:UNITY_BUILD>>:-Wno-subobject-linkage>")
endif()
if(SHIMMY_WARNINGS_AS_ERRORS)
  target_compile_options(shimmy_flags INTERFACE -Werror)
endif()
# Code for this machine's CPU (AVX-512 where it has it: the AD lanes are 8 doubles wide).
# The binaries are built where they run (README: install, build, run); turn it off for
# binaries that must run on another machine.
if(SHIMMY_NATIVE)
  include(CheckCXXCompilerFlag)
  check_cxx_compiler_flag(-march=native SHIMMY_HAS_MARCH_NATIVE)
  if(SHIMMY_HAS_MARCH_NATIVE)
    # GCC 12 reports false -Wmaybe-uninitialized, -Wuninitialized (the `__Y = __Y` of
    # _mm512_undefined, in Eigen's vectorised log) and -Warray-bounds inside its own AVX-512
    # intrinsics as Eigen and std::vector inline them; the portable builds (tests, dev)
    # keep all three warnings.
    target_compile_options(shimmy_flags INTERFACE -march=native -Wno-maybe-uninitialized -Wno-uninitialized
                                                  -Wno-array-bounds)
  endif()
endif()
# Code where no run time goes (command lines, file formats, the demos): -O2 in the release
# build, which compiles it in about 60 % of -O3's time (shimmy_analyse.cpp: 26 -> 17 s) and
# leaves the engine, the model's residuals and the reduction at -O3 (where -O2 made the
# nose gear's map 1.9 times slower).
set(SHIMMY_LIGHT_OPTIMISATION "$<$<CONFIG:Release>:-O2>")
# Shared libraries are recorded only where an object uses them: the stages that read fe.h5
# then start without Gmsh, OpenCASCADE and assimp (mesh/CMakeLists.txt).
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" OR CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  target_link_options(shimmy_flags INTERFACE -Wl,--as-needed)
endif()
if(SHIMMY_SANITIZE)
  target_compile_options(shimmy_flags INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  target_link_options(shimmy_flags INTERFACE -fsanitize=address,undefined)
endif()

if(SHIMMY_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "shimmy: SHIMMY_FUZZ needs clang (libFuzzer): use the preset 'fuzz'")
  endif()
  # Coverage for libFuzzer and the sanitizers in all of shimmy's code; the programs link
  # libFuzzer's driver (fuzz/CMakeLists.txt).
  target_compile_options(shimmy_flags INTERFACE -fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer)
  target_link_options(shimmy_flags INTERFACE -fsanitize=address,undefined)
endif()

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
  set(CMAKE_C_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
endif()
