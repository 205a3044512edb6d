# shimmy::mesh: import, tetrahedral meshing, elements, assembly, interfaces, fe.h5.
# In the order of the unity build's batches of five, balanced by each file's compile time
# (ninja compiles the last batch first): the FE model's data and its files in batches of
# their own, the units that call Gmsh or assimp (fe_model, surface, tet_mesher,
# gmsh_session) in another, so that the programs that only read fe.h5 pull no object that
# calls the mesher and, linked --as-needed, do not load it (0.12-0.17 s of start-up each).
add_library(shimmy_mesh
  assembly.cpp
  part_spec.cpp
  volume_mesh.cpp
  shape_functions.cpp
  element_type.cpp
  fe_file.cpp
  mass_properties.cpp
  inp_reader.cpp
  inp_writer.cpp
  quadrature.cpp
  fe_model.cpp
  surface.cpp
  tet_mesher.cpp
  gmsh_session.cpp
  msh_check.cpp
  interface.cpp)
add_library(shimmy::mesh ALIAS shimmy_mesh)
target_link_libraries(shimmy_mesh
  PUBLIC shimmy::io
  PRIVATE shimmy::gmsh assimp::assimp shimmy::flags)
