bsac_test(rng_test rng_test.cc PER_ISA kernels)
bsac_test(gemm_test gemm_test.cc PER_ISA kernels)
bsac_test(dense_test dense_test.cc PER_ISA kernels)
bsac_test(activation_test activation_test.cc PER_ISA kernels)
bsac_test(tanh_gaussian_test tanh_gaussian_test.cc PER_ISA kernels)
bsac_test(loss_test loss_test.cc PER_ISA kernels)
bsac_test(adam_test adam_test.cc PER_ISA kernels)
bsac_test(param_arena_test param_arena_test.cc PER_ISA kernels)
bsac_test(fma_peak_test fma_peak_test.cc PER_ISA kernels)

# The kernels again, with assertions on, so that Eigen's EIGEN_RUNTIME_NO_MALLOC check is live
# (the portable copy alone: Eigen allocates alike whatever the instruction set).
bsac_kernels_library(kernels_checked ISAS generic CHECKED)
bsac_test(no_malloc_test no_malloc_test.cc kernels_checked)
