# GoogleTest suite: tests/<room>/<file>_test.cc tests <room>/<file>.{h,cc}.
include(GoogleTest)

add_library(test_support STATIC support/numeric.cc support/process.cc support/reference_file.cc)
target_include_directories(test_support PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_definitions(test_support PRIVATE BSAC_BINARY="$<TARGET_FILE:bsac>")
target_link_libraries(test_support PUBLIC GTest::gtest PRIVATE kernels)
bsac_target_options(test_support)
add_dependencies(test_support bsac)

# Runs each test once per instruction set the CPU supports (tests/support/isa_main.cc).
add_library(test_isa_main STATIC support/isa_main.cc)
target_link_libraries(test_isa_main PUBLIC GTest::gtest PRIVATE kernels)
bsac_target_options(test_isa_main)

# bsac_test(<name> <source> [PER_ISA] [libraries...]): one test binary, its tests registered
# with ctest; PER_ISA: every test once per supported instruction set.
function(bsac_test name source)
  cmake_parse_arguments(ARG "PER_ISA" "" "LABELS" ${ARGN})
  add_executable(${name} ${source})
  if(ARG_PER_ISA)
    set(main test_isa_main)
  else()
    set(main GTest::gtest_main)
  endif()
  target_link_libraries(${name} PRIVATE ${ARG_UNPARSED_ARGUMENTS} test_support ${main})
  target_compile_definitions(${name} PRIVATE
    BSAC_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    BSAC_ASSET_DIR="${PROJECT_SOURCE_DIR}/vecenv/assets"
    BSAC_REFERENCE_DIR="${PROJECT_SOURCE_DIR}/../shared/reference/gym_mujoco_assets")
  bsac_target_options(${name})
  # ::testing::TempDir() under this build's folder: two builds' suites on one machine (CI's
  # sanitizer and release passes, a developer's build beside a CI clone) would otherwise share
  # /tmp/resume_whole and its like, and fail each other's tests.
  set(env ENVIRONMENT "TEST_TMPDIR=${BSAC_TEST_TMPDIR}/")
  if(ARG_LABELS)
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60
                         PROPERTIES TIMEOUT 600 LABELS "${ARG_LABELS}" ${env})
  else()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600 ${env})
  endif()
endfunction()
set(BSAC_TEST_TMPDIR ${CMAKE_BINARY_DIR}/test-tmp)
file(MAKE_DIRECTORY ${BSAC_TEST_TMPDIR})

# Debian's interpreter, which sees Debian's python3-numpy and python3-h5py (the rooms' Python
# tests use it).
if(EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python3 COMPONENTS Interpreter REQUIRED)

# One list per room, so that the rooms' tests can be added to independently.
add_subdirectory(kernels)
add_subdirectory(vecenv)
add_subdirectory(algo)
add_subdirectory(io)
add_subdirectory(engine)
if(BSAC_FUZZ)
  add_subdirectory(fuzz)
endif()

add_test(NAME RoomEdges COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/room_edges_test.py
                                ${PROJECT_SOURCE_DIR})
set_tests_properties(RoomEdges PROPERTIES LABELS no_sanitizer)
# The reading of the paper's figures (experiments/paper_figure.py) against a drawn one.
add_test(NAME PaperFigure COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/paper_figure_test.py
                                  ${PROJECT_SOURCE_DIR})
set_tests_properties(PaperFigure PROPERTIES LABELS no_sanitizer SKIP_REGULAR_EXPRESSION "^skipped:")
# The stratified permutation test of docs/reproduction.md (experiments/pooled_permutation.py)
# against hand-computed p-values.
add_test(NAME PooledPermutation COMMAND Python3::Interpreter
                                        ${CMAKE_CURRENT_SOURCE_DIR}/pooled_permutation_test.py
                                        ${PROJECT_SOURCE_DIR})
set_tests_properties(PooledPermutation PROPERTIES LABELS no_sanitizer)
