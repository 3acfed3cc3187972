"""Fixtures of tests/python: the C++ peers (softarm, python_env_trace) and their outputs.

ctest sets PYTHONPATH to <build>/python and names the binaries in SOFTARM_BIN and
SOFTARM_ENV_TRACE (tests/python/CMakeLists.txt); without them the tests that need them
are skipped with the reason.
"""

import os
import subprocess

import numpy as np
import pytest


def _binary(var):
    path = os.environ.get(var)
    if not path or not os.access(path, os.X_OK):
        pytest.skip(f"{var} is not set to an executable (run through ctest)")
    return path


@pytest.fixture(scope="session")
def softarm_bin():
    return _binary("SOFTARM_BIN")


@pytest.fixture(scope="session")
def env_trace_bin():
    return _binary("SOFTARM_ENV_TRACE")


def run(cmd, check=True):
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=240)
    if check and r.returncode != 0:
        raise AssertionError(f"{cmd} exited {r.returncode}: {r.stderr}")
    return r


def flags(overrides):
    out = []
    for k, v in (overrides or {}).items():
        out += [f"--{k}", str(v)]
    return out


class Trace:
    """What python_env_trace trace wrote: the C++ env's trajectory."""

    def __init__(self, d):
        n, obs_dim, steps = (int(x) for x in open(d / "dims.txt").read().split())
        self.n, self.obs_dim, self.steps = n, obs_dim, steps
        f32 = lambda name, *shape: np.fromfile(d / name, dtype=np.float32).reshape(shape)
        u8 = lambda name: np.fromfile(d / name, dtype=np.uint8).reshape(steps, n).astype(bool)
        self.actions = f32("actions.f32", steps, n, 6)
        self.obs0 = f32("obs0.f32", n, obs_dim)
        self.obs = f32("obs.f32", steps, n, obs_dim)
        self.final_obs = f32("final_obs.f32", steps, n, obs_dim)
        self.rewards = f32("rewards.f32", steps, n)
        self.terminated = u8("terminated.u8")
        self.truncated = u8("truncated.u8")


@pytest.fixture
def cpp_trace(env_trace_bin, tmp_path):
    def make(n, steps, seed, overrides=None):
        d = tmp_path / f"trace_{n}_{steps}_{seed}"
        d.mkdir()
        run([env_trace_bin, "trace", str(d), str(n), str(steps), str(seed)] + flags(overrides))
        return Trace(d)
    return make


@pytest.fixture
def cpp_policy(env_trace_bin, tmp_path):
    def make(seed=5, overrides=None):
        f = tmp_path / f"policy_{seed}.pb"
        run([env_trace_bin, "policy", str(f), str(seed)] + flags(overrides))
        return f
    return make
