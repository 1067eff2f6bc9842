find_package(GTest REQUIRED)
include(GoogleTest)

# Test data committed in the repository (small hand-made meshes and the crafted bad-file corpus).
set(COAB_TEST_DATA_DIR ${CMAKE_CURRENT_SOURCE_DIR}/data)

# coab_add_test(<target> LABEL <cpu|gpu|slow> [ENVIRONMENT var=value...] SOURCES ... LIBS ...)
# Every test of a gpu-labelled target runs with Vulkan validation on: a validation message fails it.
function(coab_add_test target)
  cmake_parse_arguments(ARG "" "LABEL" "SOURCES;LIBS;ENVIRONMENT" ${ARGN})
  if(ARG_LABEL STREQUAL "gpu")
    # Pins the validation layer and names its own leaks for LeakSanitizer (see the file).
    list(APPEND ARG_LIBS coab_validation_lsan)
  endif()
  add_executable(${target} ${ARG_SOURCES})
  target_link_libraries(${target} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main GTest::gmock
                                          coab_warnings)
  target_include_directories(${target} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${target} PRIVATE
    COAB_TEST_DATA_DIR="${COAB_TEST_DATA_DIR}"
    COAB_CLI_PATH="$<TARGET_FILE:coabstract>")
  gtest_discover_tests(${target}
    DISCOVERY_MODE PRE_TEST
    DISCOVERY_TIMEOUT 60
    PROPERTIES LABELS "${ARG_LABEL}" ENVIRONMENT "${ARG_ENVIRONMENT}")
endfunction()

# Formatting: every C++ and shared GLSL-C++ header follows the committed .clang-format.
find_program(CLANG_FORMAT clang-format)
if(CLANG_FORMAT)
  file(GLOB_RECURSE COAB_FORMATTED_SOURCES CONFIGURE_DEPENDS
    ${PROJECT_SOURCE_DIR}/engine/*.cpp ${PROJECT_SOURCE_DIR}/engine/*.h
    ${PROJECT_SOURCE_DIR}/host/*.cpp ${PROJECT_SOURCE_DIR}/host/*.h
    ${PROJECT_SOURCE_DIR}/tests/*.cpp ${PROJECT_SOURCE_DIR}/tests/*.h
    ${PROJECT_SOURCE_DIR}/compute_shaders/include/*.h)
  list(FILTER COAB_FORMATTED_SOURCES EXCLUDE REGEX "/tests/data/")
  add_test(NAME clang_format COMMAND ${CLANG_FORMAT} --dry-run --Werror ${COAB_FORMATTED_SOURCES})
  set_tests_properties(clang_format PROPERTIES LABELS cpu)
endif()

coab_add_test(coab_core_tests LABEL cpu
  SOURCES core/test_file_io.cpp
  LIBS coab_core)

coab_add_test(coab_mesh_tests LABEL cpu
  SOURCES
    mesh/test_format_detect.cpp
    mesh/test_gltf_reader.cpp
    mesh/test_obj_reader.cpp
    mesh/test_off_reader.cpp
    mesh/test_ply_reader.cpp
    mesh/test_stl_reader.cpp
    mesh/test_triangle_mesh.cpp
  LIBS coab_mesh)

coab_add_test(coab_data_tests LABEL slow
  SOURCES mesh/test_dev_collections.cpp
  LIBS coab_mesh)

coab_add_test(coab_cli_tests LABEL cpu
  SOURCES host/test_cli.cpp host/test_spectrum_cli.cpp host/test_collection_cli.cpp host/test_render_cli.cpp
  LIBS coab_core nlohmann_json::nlohmann_json)
add_dependencies(coab_cli_tests coabstract)

# The viewer (coabstract view) on a virtual X display (Xvfb) with lavapipe; every run of the
# program validates (COAB_VULKAN_VALIDATION=1 in its environment).
coab_add_test(coab_view_tests LABEL gpu
  ENVIRONMENT COAB_VULKAN_VALIDATION=1
  SOURCES host/test_view_cli.cpp
  LIBS coab_core nlohmann_json::nlohmann_json PkgConfig::STB)
add_dependencies(coab_view_tests coabstract)

coab_add_test(coab_gpu_tests LABEL gpu
  ENVIRONMENT COAB_VULKAN_VALIDATION=1
  SOURCES
    gpu/test_gpu_runtime.cpp
    gpu/test_mesh_reduce.cpp
  LIBS coab_gpu coab_mesh)

# Implicit representation (issue 4): primitives, subvolumes, CSG and blending, spectrum and scene
# files, tessellation and mesh export, the convert / export / info commands. The GPU evaluator's
# comparison with the CPU specification is a separate gpu-labelled target.
coab_add_test(coab_implicit_tests LABEL cpu
  SOURCES
    implicit/test_geometry.cpp
    implicit/test_implicit_cli.cpp
    implicit/test_mesh_writer.cpp
    implicit/test_primitives.cpp
    implicit/test_spectrum_file.cpp
    implicit/test_subvolume.cpp
    implicit/test_tessellate.cpp
  LIBS coab_implicit coab_mesh embree nlohmann_json::nlohmann_json)
target_compile_definitions(coab_implicit_tests PRIVATE
  COAB_EXAMPLES_DIR="${PROJECT_SOURCE_DIR}/scenes/examples")
add_dependencies(coab_implicit_tests coabstract)
coab_add_test(coab_implicit_gpu_tests LABEL gpu
  ENVIRONMENT COAB_VULKAN_VALIDATION=1
  SOURCES implicit/test_implicit_gpu.cpp
  LIBS coab_implicit coab_gpu)
target_compile_definitions(coab_implicit_gpu_tests PRIVATE
  COAB_EXAMPLES_DIR="${PROJECT_SOURCE_DIR}/scenes/examples")

# Multigrid diffusion (engine/diffusion): the CPU solver, grid and interpolation; and the GPU
# solver against it, on lavapipe in CI with validation on.
coab_add_test(coab_diffusion_tests LABEL cpu
  SOURCES diffusion/test_diffusion_cpu.cpp
  LIBS coab_diffusion)

coab_add_test(coab_diffusion_gpu_tests LABEL gpu
  ENVIRONMENT COAB_VULKAN_VALIDATION=1
  SOURCES diffusion/test_diffusion_gpu.cpp
  LIBS coab_diffusion coab_gpu)

# The abstraction spectrum (issue 5): point sets, symmetry, fidelity, beautification, candidate
# pools, CPU scoring, the level loop; and the GPU scoring kernel against its CPU specification.
coab_add_test(coab_abstraction_tests LABEL cpu
  SOURCES
    abstraction/test_beautify.cpp
    abstraction/test_blending.cpp
    abstraction/test_candidates.cpp
    abstraction/test_fidelity.cpp
    abstraction/test_merging.cpp
    abstraction/test_point_set.cpp
    abstraction/test_scoring_cpu.cpp
    abstraction/test_spectrum_builder.cpp
    abstraction/test_symmetry.cpp
  LIBS coab_abstraction coab_implicit coab_mesh)
# The spectrum on real meshes of the data cache (scripts/fetch_data.sh, tests/dev_data.h).
coab_add_test(coab_spectrum_data_tests LABEL slow
  SOURCES abstraction/test_cycle_guard.cpp abstraction/test_wheel_on_a_car.cpp
  LIBS coab_abstraction coab_implicit coab_mesh)
# The sample collections at the source root (scenes/default: the four chairs the symmetry tests
# measure).
target_compile_definitions(coab_abstraction_tests PRIVATE
  COAB_SCENES_DIR="${PROJECT_SOURCE_DIR}/scenes")
coab_add_test(coab_scoring_gpu_tests LABEL gpu
  ENVIRONMENT COAB_VULKAN_VALIDATION=1
  SOURCES abstraction/test_scoring_gpu.cpp abstraction/test_spectrum_gpu.cpp
  LIBS coab_abstraction coab_implicit coab_gpu coab_mesh)

# Co-abstraction (issue 6): AD histograms, the entropy objective, the level search, the spectrum
# cache and the collection pipeline with its metrics.
coab_add_test(coab_coabstraction_tests LABEL cpu
  SOURCES
    coabstraction/test_ad_histogram.cpp
    coabstraction/test_collection.cpp
    coabstraction/test_entropy.cpp
    coabstraction/test_optimizer.cpp
    coabstraction/test_spectrum_cache.cpp
  LIBS coab_coabstraction coab_abstraction coab_implicit coab_mesh)
target_compile_definitions(coab_coabstraction_tests PRIVATE
  COAB_SCENES_DIR="${PROJECT_SOURCE_DIR}/scenes")

# Rendering on the CPU (engine/render): contact sheets, the ray marcher's CPU twin, the Embree
# reference, golden images, the viewer's controls.
coab_add_test(coab_render_tests LABEL cpu
  SOURCES
    render/test_contact_sheet.cpp
    render/test_golden.cpp
    render/test_raymarch.cpp
    render/test_reference.cpp
    render/test_viewer_controls.cpp
  LIBS coab_render coab_implicit coab_mesh PkgConfig::STB)
# The GPU ray marcher against its CPU twin (lavapipe, validation on).
coab_add_test(coab_render_gpu_tests LABEL gpu
  ENVIRONMENT COAB_VULKAN_VALIDATION=1
  SOURCES render/test_raymarch_gpu.cpp
  LIBS coab_render coab_implicit coab_gpu coab_mesh)
