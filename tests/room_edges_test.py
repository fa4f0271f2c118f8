#!/usr/bin/env python3
"""Checks that the rooms link only along the edges DESIGN.md allows.

Configures the project afresh in a temporary folder with `cmake --graphviz` and compares every
edge between our libraries (and from them to external packages) with the allowed set.
Usage: room_edges_test.py SOURCE_DIR
"""
import re
import subprocess
import sys
import tempfile
from pathlib import Path

ROOMS = {"kernels", "vecenv", "algo", "io", "perf", "engine"}
# room -> what it may link to (rooms and external packages, by CMake target prefix).
ALLOWED = {
    # mvec: glibc's vector math; kernels_<isa>: its own per-instruction-set copies
    "kernels": {"Eigen3::Eigen", "bsac_openblas", "bsac_xsmm", "mvec", "kernels_generic",
                "kernels_avx2", "kernels_avx512"},
    "vecenv": {"mujoco::mujoco", "TBB::tbb"},
    "algo": {"kernels", "TBB::tbb", "tomlplusplus::tomlplusplus"},
    "io": {"hdf5::hdf5", "HDF5::HDF5"},
    "perf": {"vecenv", "algo", "kernels"},
    "engine": {"kernels", "vecenv", "algo", "io", "perf"},  # and any external package
}


def main() -> int:
    source = Path(sys.argv[1])
    with tempfile.TemporaryDirectory() as tmp:
        dot = Path(tmp) / "deps.dot"
        subprocess.run(
            ["cmake", "-S", str(source), "-B", str(Path(tmp) / "b"), f"--graphviz={dot}",
             "-DBSAC_BUILD_TESTS=OFF", "-DBSAC_BUILD_BENCH=OFF"],
            check=True, stdout=subprocess.DEVNULL)
        text = dot.read_text()
    names = dict(re.findall(r'"(node\d+)" \[ label = "([^"]+)"', text))
    edges = [(names[a], names[b]) for a, b in re.findall(r'"(node\d+)" -> "(node\d+)"', text)]
    found_rooms = {n for n in names.values() if n in ROOMS}
    errors = []
    for src, dst in edges:
        if src not in ROOMS:
            continue
        if src == "engine" and dst not in ROOMS:
            continue
        if dst not in ALLOWED[src]:
            errors.append(f"{src} -> {dst} is not an allowed edge (allowed: {sorted(ALLOWED[src])})")
    print(f"rooms: {sorted(found_rooms)}; edges from rooms: "
          f"{sorted((s, d) for s, d in edges if s in ROOMS)}")
    if "engine" not in found_rooms or "kernels" not in found_rooms:
        errors.append("the graph lacks the engine or kernels room: did the configure change?")
    for e in errors:
        print("ERROR:", e)
    return 1 if errors else 0


if __name__ == "__main__":
    sys.exit(main())
