# shimmy::mesh: import, tetrahedral meshing, elements, assembly, interfaces, fe.h5.
add_library(shimmy_mesh
  assembly.cpp
  element_type.cpp
  fe_file.cpp
  fe_model.cpp
  gmsh_session.cpp
  inp_reader.cpp
  inp_writer.cpp
  interface.cpp
  mass_properties.cpp
  msh_check.cpp
  part_spec.cpp
  quadrature.cpp
  shape_functions.cpp
  surface.cpp
  tet_mesher.cpp
  volume_mesh.cpp)
add_library(shimmy::mesh ALIAS shimmy_mesh)
target_link_libraries(shimmy_mesh
  PUBLIC shimmy::io
  PRIVATE shimmy::gmsh assimp::assimp shimmy::flags)
