# coab_gpu: the Vulkan compute runtime (context, buffers, pipelines, command batches) and the
# kernels' host drivers. Public headers (include/coab/gpu/) show no Vulkan type; src/vk_state.h
# holds the handles. The shared C++/GLSL interface headers (coab_shader_interface) are public so
# that tests and later kernels' callers use the same push-constant and record layouts.
add_library(coab_gpu
  src/buffer.cpp
  src/command_batch.cpp
  src/context.cpp
  src/mesh_reduce.cpp
  src/pipeline.cpp
  src/presenter.cpp
  src/vk_common.cpp
)
target_include_directories(coab_gpu PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(coab_gpu
  PUBLIC coab_mesh coab_core coab_shader_interface
  PRIVATE coab_warnings coab_shaders Vulkan::Vulkan)

# The validation layer's own leaks, suppressed for LeakSanitizer (src/validation_layer_lsan.cpp):
# an object library linked into test binaries and into sanitizer builds of coabstract.
add_library(coab_validation_lsan OBJECT src/validation_layer_lsan.cpp)
target_link_libraries(coab_validation_lsan PRIVATE ${CMAKE_DL_LIBS})
