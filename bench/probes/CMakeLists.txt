# Measurement cores shared by the Google Benchmark targets of bench/ and by `bsac bench`, so
# that both report the same figures from one copy of the code.
add_library(bench_probes STATIC pool_probe.cc update_probe.cc)
target_include_directories(bench_probes PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(bench_probes PUBLIC vecenv algo kernels)
bsac_target_options(bench_probes)
