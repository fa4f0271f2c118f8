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

# libbsac_env.so: the C interface of vecenv/c_api.h (Python: tools/bsac_env.py). The tasks'
# code is compiled position-independent for it; MuJoCo is a shared library already.
set_target_properties(vecenv PROPERTIES POSITION_INDEPENDENT_CODE ON)
add_library(bsac_env SHARED c_api.cc)
target_link_libraries(bsac_env PRIVATE vecenv)
target_compile_definitions(bsac_env PRIVATE BSAC_ENV_VERSION="${PROJECT_VERSION}")
# Only the bsac_env_* functions are exported (not the C++ symbols of the static vecenv).
set_target_properties(bsac_env PROPERTIES CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
target_link_options(bsac_env PRIVATE -Wl,--exclude-libs,ALL)
bsac_target_options(bsac_env)
