# Co-abstraction of a collection (paper section 4): AD histograms, the entropy objective (eq. 5-8),
# the genetic and exhaustive level search, the spectrum cache, the collection pipeline and its
# quality metrics (DESIGN.md sections 6 and 9). Public headers: include/coab/coabstraction/.
add_library(coab_coabstraction
  src/ad_histogram.cpp
  src/collection.cpp
  src/entropy.cpp
  src/metrics.cpp
  src/optimizer.cpp
  src/spectrum_cache.cpp
  src/synthetic_collection.cpp
)
target_include_directories(coab_coabstraction PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(coab_coabstraction
  PUBLIC coab_abstraction coab_implicit coab_mesh coab_core glm::glm
  PRIVATE coab_warnings PkgConfig::XXHASH Threads::Threads)
