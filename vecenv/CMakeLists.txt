# vecenv: gym-faithful MuJoCo tasks and the vectorised pool. Depends on MuJoCo and oneTBB only.
add_library(vecenv STATIC
  ant.cc
  env.cc
  half_cheetah.cc
  hopper.cc
  humanoid.cc
  inverted_double_pendulum.cc
  inverted_pendulum.cc
  model.cc
  mujoco_handlers.cc
  mujoco_version.cc
  pool.cc
  reacher.cc
  registry.cc
  rng.cc
  swimmer.cc
  walker2d.cc
)
target_include_directories(vecenv PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(vecenv PUBLIC mujoco::mujoco TBB::tbb)
# Where the task models are read from unless $BSAC_ASSET_DIR says otherwise.
target_compile_definitions(vecenv PRIVATE
  BSAC_DEFAULT_ASSET_DIR="${PROJECT_SOURCE_DIR}/vecenv/assets")
bsac_target_options(vecenv)
