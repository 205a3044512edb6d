# shimmy::mesh: import, tetrahedral meshing, elements, assembly, interfaces, fe.h5.
add_library(shimmy_mesh
  assembly.cpp
  element_type.cpp
  quadrature.cpp
  shape_functions.cpp
  volume_mesh.cpp)
add_library(shimmy::mesh ALIAS shimmy_mesh)
target_link_libraries(shimmy_mesh
  PUBLIC shimmy::io
  PRIVATE shimmy::flags)
