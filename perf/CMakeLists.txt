# perf: the measurement cores of `bsac bench` and of the Google Benchmark targets in bench/, so
# that both report the same figures from one copy of the code (pool vs raw MuJoCo, whole
# updates, batch-1 acting, the FMA peak they are divided by).
# Depends on vecenv, algo and kernels.
add_library(perf STATIC pool_probe.cc update_probe.cc)
target_include_directories(perf PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(perf PUBLIC vecenv algo kernels)
bsac_target_options(perf)
