#!/bin/bash
# Interleaved before/after of Update rows; background runs paused. Args: filter rounds
pkill -STOP -f "bsac-s13 train"; pkill -STOP -f "bsac-c57b518 train"
for round in $(seq 1 $2); do
  for bin in old new; do
    b=/work/build-portable/bench/update_bench; [ $bin = old ] && b=/work/build-old/bench/update_bench
    env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE $b --benchmark_filter="$1" --benchmark_min_time=1 2>&1 | grep "^Update" | awk -v bin=$bin -v r=$round '{print r, bin, $0}'
  done
done
pkill -CONT -f "bsac-s13 train"; pkill -CONT -f "bsac-c57b518 train"
