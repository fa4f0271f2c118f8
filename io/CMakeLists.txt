# io: HDF5 files that h5py, MATLAB or Julia read without our code (see docs/checkpoint-format.md).
# Data flow: named tensors and attributes -> H5File (row blocks, chunks, deflate, checksums)
#            -> temporary file -> fsync + rename (AtomicWrite); replay dumps and rollout files
#            are row-block writers/readers on top. Knows named tensors, not algorithms.
# Depends on HDF5 alone (private: no HDF5 type appears in our headers).
add_library(io STATIC
  h5_file.cc
  replay_dump.cc
  rollout_file.cc
)
target_include_directories(io PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(io PRIVATE hdf5::hdf5)
bsac_target_options(io)
