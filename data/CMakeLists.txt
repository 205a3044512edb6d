# Generator of the example gear's STL geometry (the STL files themselves are committed).
add_executable(nose_gear_geometry nose_gear/geometry/generate.cpp)
target_link_libraries(nose_gear_geometry PRIVATE shimmy::gmsh shimmy::io shimmy::flags)
