add_library(coab_mesh
  src/gltf_reader.cpp
  src/mesh_io.cpp
  src/mesh_writer.cpp
  src/obj_reader.cpp
  src/off_reader.cpp
  src/ply_reader.cpp
  src/stl_reader.cpp
  src/triangle_mesh.cpp
)
target_include_directories(coab_mesh PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                     PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(coab_mesh
  PUBLIC coab_core
  PRIVATE coab_warnings tinyobjloader::tinyobjloader TinyGLTF::TinyGLTF nlohmann_json::nlohmann_json)
