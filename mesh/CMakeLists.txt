# shimmy::mesh: import, tetrahedral meshing, elements, assembly, interfaces, fe.h5.
# In the order of the unity build's batches of five: the FE model's data and its files
# first, the mesher (Gmsh, assimp, the part files' geometry) in batches of their own, so
# that the programs that only read fe.h5 pull no object that calls Gmsh or assimp and,
# linked --as-needed, do not load them (0.12-0.17 s of start-up each).
add_library(shimmy_mesh
  fe_file.cpp
  assembly.cpp
  element_type.cpp
  interface.cpp
  mass_properties.cpp
  quadrature.cpp
  shape_functions.cpp
  volume_mesh.cpp
  inp_writer.cpp
  part_spec.cpp
  msh_check.cpp
  inp_reader.cpp
  fe_model.cpp
  gmsh_session.cpp
  tet_mesher.cpp
  surface.cpp)
add_library(shimmy::mesh ALIAS shimmy_mesh)
target_link_libraries(shimmy_mesh
  PUBLIC shimmy::io
  PRIVATE shimmy::gmsh assimp::assimp shimmy::flags)
