bsac_test(rng_test rng_test.cc kernels)
