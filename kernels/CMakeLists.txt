# kernels: batched numerics on caller-owned buffers.
# Data flow: ParamArena (values, grads) -> Dense/StateProjection/activations/TanhGaussian
#            forward -> losses -> backward (grads +=) -> Adam.Step -> PolyakUpdate.
# Depends on Eigen (element-wise work, the interface), LIBXSMM (products of shard-sized batches),
# OpenBLAS's SGEMM (the other products; the pthread build held to one thread) and, with AVX-512
# or AVX2, glibc's vector math library libmvec (the tanh-Gaussian head's exp, expm1 and log).
add_library(kernels STATIC
  activation.cc
  adam.cc
  dense.cc
  fma_peak.cc
  gemm.cc
  loss.cc
  param_arena.cc
  rng.cc
  tanh_gaussian.cc
)
target_include_directories(kernels PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(kernels PUBLIC Eigen3::Eigen PRIVATE bsac_xsmm bsac_openblas)
if(BSAC_NATIVE)
  target_link_libraries(kernels PRIVATE mvec)
endif()
# Lets a test forbid Eigen heap allocation (Eigen::internal::set_is_malloc_allowed(false)).
target_compile_definitions(kernels PUBLIC EIGEN_RUNTIME_NO_MALLOC)
bsac_target_options(kernels)
