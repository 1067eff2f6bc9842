# Multigrid volumetric diffusion (paper 3.3.1, eq. 1): the voxel grid, the CPU solver (the
# specification, multithreaded), the GPU solver on coab_gpu's runtime, triquadratic interpolation.
# Public headers: include/coab/diffusion/ (no Vulkan type).
add_library(coab_diffusion
  src/bandwidth.cpp
  src/gpu_solver.cpp
  src/grid.cpp
  src/hierarchy.cpp
  src/interpolate.cpp
  src/pcg_cpu.cpp
  src/plane_pipeline.cpp
  src/smoother.cpp
  src/thread_pool.cpp
  src/transfer.cpp
)
target_include_directories(coab_diffusion PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# The kernels select between computed values (free or Dirichlet, this color or the other); with
# the default -ftrapping-math GCC will not speculate the arithmetic and leaves those loops scalar.
# Without it the results are the same bits (no reassociation, no contraction: only the promise
# that floating-point exceptions are not observed).
target_compile_options(coab_diffusion PRIVATE
  $<$<CXX_COMPILER_ID:GNU,Clang>:-fno-trapping-math>)
target_link_libraries(coab_diffusion
  PUBLIC coab_core coab_gpu glm::glm
  PRIVATE coab_warnings Threads::Threads coab_shader_interface)
