# Google Benchmark mains; how to run them and the current figures: bench/README.md.

# bsac_bench(<name> <source> [libraries...])
function(bsac_bench name source)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE ${ARGN} benchmark::benchmark)
  bsac_target_options(${name})
endfunction()
bsac_bench(kernels_bench kernels_bench.cc kernels)
bsac_bench(vecenv_bench vecenv_bench.cc perf)
bsac_bench(update_bench update_bench.cc perf)
