# Implicit subvolumes, signed CSG with blending, spectrum files, tessellation (paper 3.2, 3.3.2).
# Public headers: include/coab/implicit/ (no Vulkan type; the GPU evaluator runs on coab_gpu).
find_package(meshoptimizer REQUIRED)
add_library(coab_implicit
  src/face.cpp
  src/geometry.cpp
  src/gpu_eval.cpp
  src/primitive.cpp
  src/spectrum.cpp
  src/spectrum_file.cpp
  src/subvolume.cpp
  src/tessellate.cpp
)
target_include_directories(coab_implicit PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(coab_implicit
  PUBLIC coab_gpu coab_mesh coab_core glm::glm
  PRIVATE coab_warnings nlohmann_json::nlohmann_json meshoptimizer::meshoptimizer Threads::Threads)
