# Rendering (DESIGN.md section 8): CPU contact sheets of meshes (PNG); scenes prepared for ray
# marching (instances, BVH), the GPU ray marcher (compute_shaders/raymarch.comp) and its CPU twin,
# the Embree reference on a tessellation, shading and the pen-and-ink style.
# stb (Debian libstb-dev, pkg-config "stb"): stb_image_write is compiled into libstb; stb_easy_font
# is header-only (static functions). The GPU ray marcher runs through coab/gpu/runtime.h.
add_library(coab_render
  src/camera.cpp
  src/contact_sheet.cpp
  src/gpu_raymarch.cpp
  src/reference_renderer.cpp
  src/render_scene.cpp
  src/shading.cpp
  src/viewer_controls.cpp
)
target_include_directories(coab_render PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(coab_render PUBLIC coab_implicit coab_gpu coab_mesh coab_core glm::glm
  PRIVATE coab_warnings coab_shaders coab_shader_interface embree PkgConfig::STB Threads::Threads)

# The interactive viewer (viewer.h): GLFW (Debian libglfw3-dev) windows on a Vulkan swapchain
# (coab/gpu/presenter.h). A library of its own so that nothing else links the window system.
add_library(coab_viewer src/viewer.cpp)
target_include_directories(coab_viewer PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(coab_viewer PUBLIC coab_render coab_gpu
  PRIVATE coab_warnings glfw Vulkan::Vulkan)
