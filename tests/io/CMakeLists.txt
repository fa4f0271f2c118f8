bsac_test(h5_file_test h5_file_test.cc io hdf5::hdf5)
bsac_test(replay_dump_test replay_dump_test.cc io)
bsac_test(rollout_file_test rollout_file_test.cc io)
