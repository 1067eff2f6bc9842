# The abstraction spectrum of one model (paper section 3): point set and normalized frame,
# symmetry planes, candidate pools, scoring (CPU specification and GPU kernel), beautification,
# the level loop, fidelity metrics. Public headers: include/coab/abstraction/ (no Vulkan type).
add_library(coab_abstraction
  src/beautify.cpp
  src/blending.cpp
  src/candidates.cpp
  src/fidelity.cpp
  src/incremental_field.cpp
  src/merging.cpp
  src/point_set.cpp
  src/scoring_cpu.cpp
  src/scoring_gpu.cpp
  src/spectrum_builder.cpp
  src/symmetry.cpp
)
target_include_directories(coab_abstraction PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(coab_abstraction
  PUBLIC coab_implicit coab_diffusion coab_mesh coab_core glm::glm
  PRIVATE coab_gpu coab_warnings coab_shader_interface Threads::Threads)
