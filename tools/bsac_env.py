#!/usr/bin/python3
"""The engine's MuJoCo tasks from Python, through libbsac_env.so (vecenv/c_api.h) and ctypes.

The env is the one `bsac train` steps, bit for bit: Env("Walker2d-v2", seed=3) is env 0 of a
`bsac train --task Walker2d-v2 --seed 3` run. The interface follows gymnasium's:

    env = Env("Hopper-v2", seed=0)
    obs = env.reset()                                        # float32 [obs_size]
    obs, reward, terminated, truncated, info = env.step(a)   # a: [action_size], env units

An episode that ended must be reset before the next step. Errors (an unknown task, a
wrong-shaped or non-finite action, a step after the end) raise ValueError with the engine's
message. snapshot() and restore() save and continue the env's whole state, for exact resume.

The library is found from `library=`, else $BSAC_ENV_LIBRARY, else the build folders beside
this file (build*/vecenv/libbsac_env.so). Needs numpy (Debian: python3-numpy, /usr/bin/python3).
"""
import ctypes
import glob
import os

import numpy as np

TERMINATED, TRUNCATED, DIVERGED = 1, 2, 4


def find_library():
    """$BSAC_ENV_LIBRARY, else the README's build folder (build/), else the only other build
    folder that has one. Sanitizer builds' libraries do not load into a plain python3."""
    path = os.environ.get("BSAC_ENV_LIBRARY")
    if path:
        return path
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    default = os.path.join(root, "build", "vecenv", "libbsac_env.so")
    if os.path.exists(default):
        return default
    found = glob.glob(os.path.join(root, "build*", "vecenv", "libbsac_env.so"))
    if len(found) == 1:
        return found[0]
    if not found:
        raise FileNotFoundError(
            "libbsac_env.so not found: build the project (bash scripts/test.sh, or cmake "
            "--build build) or set BSAC_ENV_LIBRARY to its path")
    raise FileNotFoundError("several builds have libbsac_env.so (" + ", ".join(sorted(found)) +
                            "); set BSAC_ENV_LIBRARY to the one to use")


def load(library=None):
    lib = ctypes.CDLL(library or find_library())
    env_p, f32_p, f64_p = ctypes.c_void_p, ctypes.POINTER(ctypes.c_float), ctypes.POINTER(
        ctypes.c_double)
    signatures = {
        "bsac_env_last_error": (ctypes.c_char_p, []),
        "bsac_env_version": (ctypes.c_char_p, []),
        "bsac_env_task_names": (ctypes.c_char_p, []),
        "bsac_env_create": (env_p, [ctypes.c_char_p, ctypes.c_uint64, ctypes.c_uint64]),
        "bsac_env_destroy": (None, [env_p]),
        "bsac_env_obs_size": (ctypes.c_int, [env_p]),
        "bsac_env_action_size": (ctypes.c_int, [env_p]),
        "bsac_env_max_episode_steps": (ctypes.c_int, [env_p]),
        "bsac_env_dt": (ctypes.c_double, [env_p]),
        "bsac_env_action_bounds": (None, [env_p, f64_p, f64_p]),
        "bsac_env_reset": (ctypes.c_int, [env_p, f32_p]),
        "bsac_env_step": (ctypes.c_int, [env_p, f32_p, f32_p, f64_p]),
        "bsac_env_snapshot": (ctypes.c_size_t, [env_p, ctypes.c_char_p, ctypes.c_size_t]),
        "bsac_env_restore": (ctypes.c_int, [env_p, ctypes.c_char_p, ctypes.c_size_t]),
    }
    for name, (restype, argtypes) in signatures.items():
        fn = getattr(lib, name)
        fn.restype, fn.argtypes = restype, argtypes
    return lib


_lib = None


def library(path=None):
    global _lib
    if _lib is None or path is not None:
        _lib = load(path)
    return _lib


def task_names(lib_path=None):
    return library(lib_path).bsac_env_task_names().decode().split(",")


def _f32(a):
    return a.ctypes.data_as(ctypes.POINTER(ctypes.c_float))


class Env:
    def __init__(self, task, seed=0, env_id=0, library_path=None):
        self._env = None
        self._lib = library(library_path)
        self._env = self._lib.bsac_env_create(task.encode(), seed, env_id)
        if not self._env:
            raise ValueError(self._lib.bsac_env_last_error().decode())
        self.task = task
        self.obs_size = self._lib.bsac_env_obs_size(self._env)
        self.action_size = self._lib.bsac_env_action_size(self._env)
        self.max_episode_steps = self._lib.bsac_env_max_episode_steps(self._env)
        self.dt = self._lib.bsac_env_dt(self._env)
        self.low = np.zeros(self.action_size)
        self.high = np.zeros(self.action_size)
        self._lib.bsac_env_action_bounds(
            self._env, self.low.ctypes.data_as(ctypes.POINTER(ctypes.c_double)),
            self.high.ctypes.data_as(ctypes.POINTER(ctypes.c_double)))
        self._obs = np.zeros(self.obs_size, dtype=np.float32)
        self._action = np.zeros(self.action_size, dtype=np.float32)
        self._reward = ctypes.c_double()

    def reset(self):
        if self._lib.bsac_env_reset(self._env, _f32(self._obs)) < 0:
            raise RuntimeError(self._lib.bsac_env_last_error().decode())
        return self._obs.copy()

    def step(self, action):
        a = np.asarray(action, dtype=np.float32)
        if a.shape != (self.action_size,):
            raise ValueError(f"{self.task}: action of shape {a.shape}, expected "
                             f"({self.action_size},)")
        self._action[:] = a
        flags = self._lib.bsac_env_step(self._env, _f32(self._action), _f32(self._obs),
                                        ctypes.byref(self._reward))
        if flags < 0:
            raise ValueError(self._lib.bsac_env_last_error().decode())
        return (self._obs.copy(), self._reward.value, bool(flags & TERMINATED),
                bool(flags & TRUNCATED), {"diverged": bool(flags & DIVERGED)})

    def snapshot(self):
        """The env's whole state as bytes (restore() continues from it bit for bit)."""
        size = self._lib.bsac_env_snapshot(self._env, None, 0)
        if size == 0:
            raise RuntimeError(self._lib.bsac_env_last_error().decode())
        buf = ctypes.create_string_buffer(size)
        self._lib.bsac_env_snapshot(self._env, buf, size)
        return buf.raw

    def restore(self, snapshot):
        if self._lib.bsac_env_restore(self._env, snapshot, len(snapshot)) < 0:
            raise ValueError(self._lib.bsac_env_last_error().decode())

    def close(self):
        if self._env:
            self._lib.bsac_env_destroy(self._env)
            self._env = None

    def __del__(self):
        self.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
