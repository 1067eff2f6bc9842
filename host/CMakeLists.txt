add_executable(coabstract
  main.cpp
  cmd_devices.cpp
  cmd_info.cpp
)
target_link_libraries(coabstract PRIVATE coab_gpu coab_mesh coab_core CLI11::CLI11
                                         nlohmann_json::nlohmann_json coab_warnings)
