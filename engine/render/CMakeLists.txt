# Rendering (DESIGN.md section 8). So far: CPU contact sheets of meshes, written as PNG.
# stb (Debian libstb-dev, pkg-config "stb"): stb_image_write is compiled into libstb; stb_easy_font
# is header-only (static functions).
add_library(coab_render
  src/contact_sheet.cpp
)
target_include_directories(coab_render PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(coab_render PUBLIC coab_core glm::glm
  PRIVATE coab_warnings PkgConfig::STB Threads::Threads)
