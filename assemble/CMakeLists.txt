# shimmy::assemble: the multibody model (model.toml), its equations of motion as a
# descriptor system for the continuation engine, the DOF budget, and model.h5.
add_library(shimmy_assemble
  budget.cpp
  model.cpp
  curve.cpp
  model_file.cpp
  model_h5.cpp
  multibody.cpp)
add_library(shimmy::assemble ALIAS shimmy_assemble)
target_link_libraries(shimmy_assemble
  PUBLIC shimmy::reduce shimmy::io
  PRIVATE shimmy::flags)
