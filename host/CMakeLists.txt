add_executable(coabstract
  main.cpp
  cmd_bench.cpp
  cmd_devices.cpp
  cmd_info.cpp
  cmd_convert.cpp
  cmd_export.cpp
  cmd_info_coab.cpp
  cmd_collection.cpp
  cmd_render.cpp
  cmd_spectrum.cpp
  cmd_view.cpp
  host_paths.cpp
  scene_input.cpp
  spectrum_flags.cpp
)
target_link_libraries(coabstract PRIVATE coab_coabstraction coab_abstraction coab_viewer coab_render coab_diffusion coab_implicit coab_gpu coab_mesh coab_core
                                         CLI11::CLI11
                                         nlohmann_json::nlohmann_json coab_warnings)
if(COAB_SANITIZE)
  # Its tests run it under Vulkan validation: the layer's own leaks are not ours.
  target_link_libraries(coabstract PRIVATE coab_validation_lsan)
endif()
