# Build options of the BSAC engine and the compile flags of our own targets.
option(BSAC_NATIVE "Compile our targets other than the kernels' per-ISA copies for this machine (-march=native); the default binary runs on any x86-64" OFF)
option(BSAC_WERROR "Treat compiler warnings in our targets as errors (CI turns this on)" OFF)
option(BSAC_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(BSAC_TSAN "Build with ThreadSanitizer (exclusive with BSAC_SANITIZE)" OFF)
option(BSAC_FUZZ "Build the libFuzzer harnesses under tests/fuzz (clang; with BSAC_SANITIZE in CI)" OFF)
option(BSAC_BUILD_TESTS "Build the GoogleTest suite under tests/" ON)
option(BSAC_BUILD_BENCH "Build the Google Benchmark targets under bench/" ON)

if(BSAC_SANITIZE AND BSAC_TSAN)
  message(FATAL_ERROR "BSAC_SANITIZE and BSAC_TSAN cannot be combined; choose one.")
endif()

if(BSAC_FUZZ AND NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "BSAC_FUZZ needs clang's libFuzzer: configure with "
                      "CC=clang CXX=clang++ (Debian packages clang, libclang-rt-14-dev).")
endif()

if(CMAKE_CXX_FLAGS MATCHES "fast-math|Ofast")
  message(FATAL_ERROR "-ffast-math/-Ofast break NaN checks, finite differences and "
                      "reproducibility; remove them from CMAKE_CXX_FLAGS.")
endif()

find_program(BSAC_CCACHE ccache)
if(BSAC_CCACHE)
  set(CMAKE_C_COMPILER_LAUNCHER ${BSAC_CCACHE})
  set(CMAKE_CXX_COMPILER_LAUNCHER ${BSAC_CCACHE})
endif()

# bsac_target_options(<target> [NO_NATIVE]): warnings, SIMD and sanitizer flags for a target
# of ours (NO_NATIVE: the kernels' per-ISA copies, which bring their own -march).
function(bsac_target_options target)
  cmake_parse_arguments(ARG "NO_NATIVE" "" "" ${ARGN})
  # -fno-math-errno lets sqrt vectorise (Adam); results stay IEEE-exact, unlike -ffast-math.
  target_compile_options(${target} PRIVATE -Wall -Wextra -fno-math-errno)
  if(BSAC_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
  if(BSAC_NATIVE AND NOT ARG_NO_NATIVE)
    target_compile_options(${target} PRIVATE -march=native)
  endif()
  # Coverage for libFuzzer's guidance; the per-ISA SIMD copies hold no input parsing.
  if(BSAC_FUZZ AND NOT ARG_NO_NATIVE)
    target_compile_options(${target} PRIVATE -fsanitize=fuzzer-no-link)
  endif()
endfunction()

# Sanitizers apply to the whole build, so that the libraries and tests agree on the runtime.
if(BSAC_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
elseif(BSAC_TSAN)
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
endif()
