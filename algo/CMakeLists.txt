# algo: the learner interface and registry, settings tables, BSN specs, the DAG actor, twin
# critics, replay buffer and the BSAC learner.
# Data flow: Learner.Observe -> ReplayBuffer; Learner.Learn -> ReplayBuffer.Sample ->
#            BsacLearner.Update (shards over a oneTBB arena, a copy of the networks per thread:
#            DagActor / Critic forward and backward on kernels) -> Adam -> Polyak.
# Depends on kernels, oneTBB (the shard arena) and toml++ (spec files, bsn_toml.cc only).
add_library(algo STATIC
  actor.cc
  bsac.cc
  bsac_interface.cc
  bsn.cc
  bsn_toml.cc
  critic.cc
  learner.cc
  mlp.cc
  off_policy.cc
  ppo.cc
  registry.cc
  replay.cc
  running_stats.cc
  settings.cc
  shard_arena.cc
  td3.cc
  thread_copies.cc
)
target_include_directories(algo PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(algo PUBLIC kernels PRIVATE TBB::tbb tomlplusplus::tomlplusplus)
bsac_target_options(algo)
