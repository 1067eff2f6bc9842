add_library(coab_gpu
  src/placeholder.cpp
)
target_include_directories(coab_gpu PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(coab_gpu
  PUBLIC coab_mesh coab_core
  PRIVATE coab_warnings coab_shaders coab_shader_interface Vulkan::Vulkan)
