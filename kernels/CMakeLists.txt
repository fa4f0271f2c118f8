# kernels: batched numerics on caller-owned buffers. Depends on Eigen only.
add_library(kernels STATIC
  rng.cc
)
target_include_directories(kernels PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(kernels PUBLIC Eigen3::Eigen)
bsac_target_options(kernels)
