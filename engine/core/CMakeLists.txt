add_library(coab_core
  src/file_io.cpp
  src/result.cpp
)
target_include_directories(coab_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(coab_core PUBLIC glm::glm PRIVATE coab_warnings)
