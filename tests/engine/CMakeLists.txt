bsac_test(cli_test cli_test.cc engine)
bsac_test(config_test config_test.cc engine)
bsac_test(metrics_test metrics_test.cc engine)
bsac_test(trainer_state_test trainer_state_test.cc engine)
bsac_test(trainer_test trainer_test.cc engine)
bsac_test(checkpoint_test checkpoint_test.cc engine)
bsac_test(resume_test resume_test.cc engine tomlplusplus::tomlplusplus)
bsac_test(rollout_test rollout_test.cc engine)
bsac_test(bench_test bench_test.cc engine)
bsac_test(learner_interface_test learner_interface_test.cc engine)
bsac_test(report_test report_test.cc engine fmt::fmt)
bsac_test(sweep_test sweep_test.cc engine io)
if(BSAC_MPI)
  # Open MPI's own allocations are reported as leaks under LeakSanitizer: Release pass only.
  bsac_test(sweep_mpi_test sweep_mpi_test.cc engine io LABELS no_sanitizer)
endif()
bsac_test(td3_run_test td3_run_test.cc engine io)
bsac_test(ppo_run_test ppo_run_test.cc engine io)
bsac_test(isa_test isa_test.cc engine)
# Our TD3 update against PyTorch at a real run's sizes; skipped without python3-torch.
add_test(NAME Td3ProbePython
         COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/td3_probe_test.py
                 $<TARGET_FILE:bsac> $<TARGET_FILE:td3_trajectory> ${BSAC_TEST_TMPDIR})
set_tests_properties(Td3ProbePython PROPERTIES LABELS no_sanitizer SKIP_RETURN_CODE 77)
