# Warning and sanitizer flags shared by every shimmy target (via shimmy::flags).
add_library(shimmy_flags INTERFACE)
add_library(shimmy::flags ALIAS shimmy_flags)
target_compile_options(shimmy_flags INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wold-style-cast -Wcast-align
  -Woverloaded-virtual -Wdouble-promotion -Wformat=2 -Wimplicit-fallthrough)
if(SHIMMY_WARNINGS_AS_ERRORS)
  target_compile_options(shimmy_flags INTERFACE -Werror)
endif()
if(SHIMMY_SANITIZE)
  target_compile_options(shimmy_flags INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  target_link_options(shimmy_flags INTERFACE -fsanitize=address,undefined)
endif()

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
  set(CMAKE_C_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
endif()
