#!/bin/bash
# A/B: update_bench old vs new (thread copies), interleaved, OpenBLAS overrides unset.
unset OPENBLAS_CORETYPE OPENBLAS_L2_SIZE
f=${F:-'^Update/(sac/Hopper|hopper-3p/Hopper|sac/Walker2d|walker2d-5p/Walker2d|sac/Humanoid|humanoid-5p/Humanoid)/batch:(256|1024)/threads:(1|2)/'}
for r in 1 2; do
 for v in old new; do
  /tmp/xw/update_bench.$v --benchmark_filter="$f" --benchmark_min_time=1 2>/dev/null | awk -v v=$v '/^Update/{for(i=1;i<=NF;i++) if($i ~ /updates_per_s=/ || $i ~ /core_to_core/) o=o" "$i; print v, $1, o; o=""}'
 done
done
