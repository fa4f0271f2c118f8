#!/bin/bash
# Interleaved before/after of the batch-1 Act rows; background runs paused.
pkill -STOP -f "bsac-s13 train"; pkill -STOP -f "bsac-c57b518 train"
for round in 1 2 3; do
  for bin in old new; do
    b=/work/build-portable/bench/update_bench; [ $bin = old ] && b=/work/build-old/bench/update_bench
    for isa in avx512 avx2; do
      BSAC_ISA=$isa env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE $b --benchmark_filter='^Act/(sac|hopper-3p|walker2d-5p|humanoid-5p)/(Hopper|Walker2d|Humanoid)-v3/batch:1/threads:1' --benchmark_min_time=0.5 2>&1 | grep "^Act" | awk -v isa=$isa -v bin=$bin -v r=$round '{print r, bin, isa, $1, $2, $6, $7, $8}'
    done
  done
done
pkill -CONT -f "bsac-s13 train"; pkill -CONT -f "bsac-c57b518 train"
