add_library(coab_core
  src/file_io.cpp
  src/result.cpp
  src/strict_json.cpp
  src/utf8.cpp
)
target_include_directories(coab_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(coab_core PUBLIC glm::glm nlohmann_json::nlohmann_json PRIVATE coab_warnings)
