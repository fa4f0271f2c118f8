# libFuzzer harnesses (BSAC_FUZZ=ON with clang; docs/reliability.md). Each is a program for long
# runs by hand and a ctest (label fuzz) that fuzzes for BSAC_FUZZ_SECONDS from its committed seed
# corpus corpus/<name>/, failing on a crash, a leak, an input slower than 10 s, an allocation
# over 2 GB or an uncaught exception.
set(BSAC_FUZZ_SECONDS 60 CACHE STRING "Seconds each fuzz test runs under ctest")

add_library(fuzz_support STATIC fuzz_support.cc)
target_include_directories(fuzz_support PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(fuzz_support PUBLIC engine PRIVATE hdf5::hdf5)
bsac_target_options(fuzz_support)

function(bsac_fuzzer name)
  add_executable(${name} ${name}.cc)
  target_link_libraries(${name} PRIVATE fuzz_support ${ARGN})
  bsac_target_options(${name})
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  add_test(NAME ${name}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzzer.sh $<TARGET_FILE:${name}>
                   ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name} ${BSAC_FUZZ_SECONDS}
                   ${CMAKE_CURRENT_BINARY_DIR}/${name}.work)
  math(EXPR timeout "${BSAC_FUZZ_SECONDS} + 120")
  set_tests_properties(${name} PROPERTIES LABELS fuzz TIMEOUT ${timeout})
endfunction()

bsac_fuzzer(fuzz_bsn_spec)
bsac_fuzzer(fuzz_run_config)
bsac_fuzzer(fuzz_grid)
bsac_fuzzer(fuzz_checkpoint)
bsac_fuzzer(fuzz_replay_dump)
bsac_fuzzer(fuzz_rollout)
