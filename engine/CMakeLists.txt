# engine: run configuration, the trainer loop and the `bsac` program. Depends on every room.
# Data flow: bsac (cli.cc) -> RunConfig (config.cc: the engine's and the algorithm's settings
#            tables; defaults < TOML < flags) -> Trainer (trainer.cc: Pool -> algo::Learner
#            Explore / Observe / Learn, EvaluatePolicy in policy.cc) -> metrics.csv,
#            learning_curve.png (plot.cc, gnuplot), checkpoints; `bsac bench` (bench.cc) runs
#            the measurement cores of perf/ and the trainer.
configure_file(version.h.in ${CMAKE_CURRENT_BINARY_DIR}/include/engine/version.h @ONLY)
# The source's commit, looked up at every build (run records and checkpoints name it).
set(BSAC_GIT_COMMIT_CC ${CMAKE_CURRENT_BINARY_DIR}/git_commit.cc)
add_custom_target(bsac_git_commit
  COMMAND ${CMAKE_COMMAND} -DSRC=${PROJECT_SOURCE_DIR} -DOUT=${BSAC_GIT_COMMIT_CC}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/git_commit.cmake
  BYPRODUCTS ${BSAC_GIT_COMMIT_CC}
  COMMENT "Looking up the source's git commit")

add_library(engine STATIC
  bench.cc
  checkpoint.cc
  checkpoint_keeper.cc
  cli.cc
  config.cc
  grid_tables.cc
  metrics.cc
  plot.cc
  policy.cc
  provenance.cc
  progress.cc
  replay_io.cc
  report.cc
  rollout.cc
  signals.cc
  sweep.cc
  trainer.cc
  trainer_state.cc
  ${BSAC_GIT_COMMIT_CC}
)
add_dependencies(engine bsac_git_commit)
target_include_directories(engine PUBLIC ${PROJECT_SOURCE_DIR}
                                  PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/include)
target_link_libraries(engine PUBLIC vecenv algo io kernels
                             PRIVATE perf CLI11::CLI11 fmt::fmt tomlplusplus::tomlplusplus
                                     nlohmann_json::nlohmann_json)
bsac_target_options(engine)
if(BSAC_MPI)
  target_link_libraries(engine PRIVATE MPI::MPI_CXX)
  target_compile_definitions(engine PRIVATE BSAC_WITH_MPI)
endif()

add_executable(bsac main.cc)
target_link_libraries(bsac PRIVATE engine)
bsac_target_options(bsac)
