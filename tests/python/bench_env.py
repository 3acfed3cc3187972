#!/usr/bin/env python3
"""The vector env stepped from Python against the C++ env's own rate, in one run.

    PYTHONPATH=build/python /usr/bin/python3 tests/python/bench_env.py --softarm build/bin/softarm

Pins itself (and so the `softarm bench env` child) to one CPU and, per preset (default:
the env the workers step; paper: the cheapest step, 9 observations, so the Python
overhead weighs most), writes a configuration `preset = NAME` and alternates rounds: the
C++ peer
`softarm bench env --rollout.num_envs N --config FILE` (BatchedReachEnv::Step +
ResetFinished on pre-drawn actions, on one core) and softarm.VectorReachEnv(N).step() on
the same kind of pre-drawn actions, each returning fresh numpy arrays (obs, rewards,
terminated, truncated, info with final_obs). Then single-env softarm.ReachEnv.step() calls.
Prints key=value lines (PRESET.key: medians over the rounds); exit 1 when a "Done means"
figure of issue 31 is missed for a preset (ratio < 0.8 or a single step > 5 us).
"""

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

import softarm


def cpp_rate(softarm_bin, n, seconds, conf):
    out = subprocess.run([softarm_bin, "bench", "env", "--rollout.num_envs", str(n),
                          "--seconds", str(seconds), "--config", conf],
                         capture_output=True, text=True, check=True).stdout
    fields = dict(line.split("=", 1) for line in out.split() if "=" in line)
    return float(fields["env_steps_per_s"])


def python_rate(n, seconds, conf):
    env = softarm.VectorReachEnv(n, config=conf, seed=1)
    env.reset()
    rng = np.random.default_rng(1)
    actions = [rng.uniform(-1, 1, (n, 6)).astype(np.float32) for _ in range(8)]
    for i in range(20):
        env.step(actions[i % 8])
    calls = 0
    start = time.perf_counter()
    deadline = start + seconds
    now = start
    while now < deadline:
        for i in range(16):
            env.step(actions[i % 8])
        calls += 16
        now = time.perf_counter()
    return calls * n / (now - start)


def single_step_us(seconds, conf):
    env = softarm.ReachEnv(config=conf, seed=1)
    env.reset()
    action = np.random.default_rng(2).uniform(-1, 1, 6).astype(np.float32)
    steps, stepping = 0, 0.0
    deadline = time.perf_counter() + seconds
    while time.perf_counter() < deadline:
        t0 = time.perf_counter()
        taken = 0
        while taken < 200:
            _, _, terminated, truncated, _ = env.step(action)
            taken += 1
            if terminated or truncated:
                break
        stepping += time.perf_counter() - t0
        steps += taken
        env.reset()
    return stepping / steps * 1e6


def measure(a, preset):
    with tempfile.NamedTemporaryFile("w", suffix=".conf", delete=False) as f:
        f.write(f"preset = {preset}\n")
        conf = f.name
    try:
        cpp, py = [], []
        for _ in range(a.rounds):
            cpp.append(cpp_rate(a.softarm, a.num_envs, a.seconds, conf))
            py.append(python_rate(a.num_envs, a.seconds, conf))
        single = [single_step_us(a.seconds / 2, conf) for _ in range(a.rounds)]
    finally:
        os.unlink(conf)
    cpp_m, py_m, single_m = statistics.median(cpp), statistics.median(py), statistics.median(single)
    ratio = py_m / cpp_m
    print(f"{preset}.cpp_env_steps_per_s={cpp_m:.0f}")
    print(f"{preset}.python_env_steps_per_s={py_m:.0f}")
    print(f"{preset}.python_over_cpp={ratio:.3f}")
    print(f"{preset}.cpp_rounds={','.join(f'{x:.0f}' for x in cpp)}")
    print(f"{preset}.python_rounds={','.join(f'{x:.0f}' for x in py)}")
    print(f"{preset}.single_env_step_us={single_m:.3f}")
    return ratio >= 0.8 and single_m <= 5.0


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--softarm", default="build/bin/softarm", help="the softarm binary")
    p.add_argument("--num-envs", type=int, default=4096)
    p.add_argument("--seconds", type=float, default=3.0, help="per round and side")
    p.add_argument("--rounds", type=int, default=3)
    p.add_argument("--presets", default="default,paper", help="comma-separated presets")
    p.add_argument("--cpu", type=int, default=None, help="CPU to pin to (default: the first allowed)")
    a = p.parse_args()
    cpu = a.cpu if a.cpu is not None else min(os.sched_getaffinity(0))
    os.sched_setaffinity(0, {cpu})
    print("bench=python_env")
    print(f"cpu={cpu}")
    print(f"num_envs={a.num_envs}")
    print(f"rounds={a.rounds}")
    ok = all([measure(a, preset) for preset in a.presets.split(",")])
    print(f"meets_issue_31={'yes' if ok else 'no'}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
