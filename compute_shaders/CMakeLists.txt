# GLSL compute kernels. Headers under include/ are shared with C++ (see include/coab_shared.h).
coab_add_shader_library(coab_shaders
  INCLUDE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/include
  SOURCES
    mesh_reduce.comp
)
# C++ sources include the shared headers as <coab_shaders/...>.
add_library(coab_shader_interface INTERFACE)
target_include_directories(coab_shader_interface INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
