# Writes OUT from the template IN with the project's version and the source tree's git
# revision (`git describe --always --dirty`). Run at every build (the shimmy_version target
# of the top-level CMakeLists.txt) as well as at configure time, so that the revision in
# every output file's `created_by` is the one that was built, not the one last configured.
# configure_file rewrites OUT only when its text changes: an unchanged revision rebuilds
# nothing.
#   cmake -DSRC=<source dir> -DIN=<template> -DOUT=<header> -DPROJECT_VERSION=<x.y.z>
#         [-DGIT_EXECUTABLE=<git>] -P GitRevision.cmake
set(SHIMMY_GIT_REVISION "unknown")
if(GIT_EXECUTABLE AND EXISTS "${SRC}/.git")
  execute_process(COMMAND "${GIT_EXECUTABLE}" describe --always --dirty --abbrev=12
                  WORKING_DIRECTORY "${SRC}"
                  OUTPUT_VARIABLE SHIMMY_GIT_REVISION OUTPUT_STRIP_TRAILING_WHITESPACE
                  ERROR_QUIET)
  if(NOT SHIMMY_GIT_REVISION)
    set(SHIMMY_GIT_REVISION "unknown")
  endif()
endif()
configure_file("${IN}" "${OUT}" @ONLY)
