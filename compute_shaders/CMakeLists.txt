# GLSL compute kernels. Headers under include/coab_shaders/ are shared with C++ (see
# include/coab_shaders/shared.h); test_*.comp are the GPU runtime's test kernels.
coab_add_shader_library(coab_shaders
  INCLUDE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/include
  SOURCES
    diffusion_coarse.comp
    diffusion_coarsen.comp
    diffusion_fine.comp
    diffusion_fine_dot.comp
    diffusion_interpolate.comp
    diffusion_reduce.comp
    diffusion_restrict.comp
    diffusion_setup.comp
    implicit_eval.comp
    mesh_reduce.comp
    mesh_reduce_combine.comp
    raymarch.comp
    scoring.comp
    test_scale_offset.comp
)
# C++ sources include the shared headers as <coab_shaders/...>.
add_library(coab_shader_interface INTERFACE)
target_include_directories(coab_shader_interface INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
