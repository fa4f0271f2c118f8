bsac_test(mujoco_version_test mujoco_version_test.cc vecenv)
bsac_test(model_files_test model_files_test.cc vecenv)
bsac_test(hopper_test hopper_test.cc vecenv)
bsac_test(walker2d_test walker2d_test.cc vecenv)
bsac_test(humanoid_test humanoid_test.cc vecenv)
bsac_test(pool_test pool_test.cc vecenv)
bsac_test(half_cheetah_test half_cheetah_test.cc vecenv)
bsac_test(ant_test ant_test.cc vecenv)
bsac_test(swimmer_test swimmer_test.cc vecenv)
bsac_test(reacher_test reacher_test.cc vecenv)
bsac_test(inverted_pendulum_test inverted_pendulum_test.cc vecenv)
bsac_test(inverted_double_pendulum_test inverted_double_pendulum_test.cc vecenv)
bsac_test(vecenv_rng_test rng_test.cc vecenv)  # kernels has an rng_test
bsac_test(mujoco_handlers_test mujoco_handlers_test.cc vecenv)
bsac_test(model_test model_test.cc vecenv)
bsac_test(registry_test registry_test.cc vecenv)
bsac_test(env_test env_test.cc vecenv)
bsac_test(c_api_test c_api_test.cc bsac_env vecenv)
# The Python wrapper (tools/bsac_env.py) replays `bsac rollout` files; needs numpy and h5py.
add_test(NAME BsacEnvPython
         COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/bsac_env_test.py
                 $<TARGET_FILE:bsac> $<TARGET_FILE:bsac_env> ${BSAC_TEST_TMPDIR})
set_tests_properties(BsacEnvPython PROPERTIES LABELS no_sanitizer)
