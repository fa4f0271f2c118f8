# vecenv: gym-faithful MuJoCo tasks and the vectorised pool. Depends on MuJoCo and oneTBB only.
add_library(vecenv STATIC
  mujoco_version.cc
)
target_include_directories(vecenv PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(vecenv PUBLIC mujoco::mujoco TBB::tbb)
bsac_target_options(vecenv)
