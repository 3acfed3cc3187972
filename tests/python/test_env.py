"""softarm.ReachEnv / VectorReachEnv: the C++ env's trajectories (python_env_trace runs
BatchedReachEnv with a worker's Step() + ResetFinished() loop), Gymnasium's conventions,
and refused input."""

import numpy as np
import pytest

import softarm

# Short episodes, so that a few dozen steps cross several resets.
SHORT = {"env.max_steps": 15}
CASES = [
    ("default", SHORT),
    ("paper", SHORT),
    ("default", {**SHORT, "env.start": "random", "env.task.moving_fraction": 1}),
]


def ids(case):
    preset, over = case
    return preset + ("+" + ",".join(f"{k}={v}" for k, v in over.items()) if over else "")


@pytest.mark.parametrize("case", CASES, ids=[ids(c) for c in CASES])
def test_vector_env_gives_the_cpp_trajectory(cpp_trace, case):
    preset, over = case
    n, steps, seed = 5, 50, 11
    cpp = cpp_trace(n, steps, seed, {"preset": preset, **over})
    env = softarm.VectorReachEnv(n, preset=preset, overrides=over, seed=seed)
    obs, info = env.reset()
    assert obs.dtype == np.float32 and obs.shape == (n, cpp.obs_dim)
    np.testing.assert_array_equal(obs, cpp.obs0)
    ended = 0
    for t in range(steps):
        obs, rew, term, trunc, info = env.step(cpp.actions[t])
        np.testing.assert_array_equal(obs, cpp.obs[t])
        np.testing.assert_array_equal(rew, cpp.rewards[t])
        np.testing.assert_array_equal(term, cpp.terminated[t])
        np.testing.assert_array_equal(trunc, cpp.truncated[t])
        done = term | trunc
        np.testing.assert_array_equal(info["_final_obs"], done)
        np.testing.assert_array_equal(info["final_obs"], cpp.final_obs[t])
        ended += done.sum()
    assert ended >= n * 3  # the resets were exercised


def test_single_env_with_resets_gives_the_cpp_trajectory(cpp_trace):
    steps, seed = 60, 3
    cpp = cpp_trace(1, steps, seed, {"preset": "default", **SHORT})
    env = softarm.ReachEnv(preset="default", overrides=SHORT)
    obs, info = env.reset(seed=seed)
    np.testing.assert_array_equal(obs, cpp.obs0[0])
    resets = 0
    for t in range(steps):
        obs, reward, terminated, truncated, info = env.step(cpp.actions[t, 0])
        assert isinstance(reward, float) and isinstance(terminated, bool)
        np.testing.assert_array_equal(obs, cpp.final_obs[t, 0])
        assert reward == cpp.rewards[t, 0]
        assert (terminated, truncated) == (cpp.terminated[t, 0], cpp.truncated[t, 0])
        if terminated or truncated:
            obs, info = env.reset()
            resets += 1
            np.testing.assert_array_equal(obs, cpp.obs[t, 0])
    assert resets >= 3


def test_an_env_does_not_depend_on_the_batch_size():
    a = softarm.VectorReachEnv(3, seed=4)
    b = softarm.VectorReachEnv(8, seed=4)
    rng = np.random.default_rng(0)
    oa, _ = a.reset()
    ob, _ = b.reset()
    np.testing.assert_array_equal(oa, ob[:3])
    for _ in range(30):
        act = rng.uniform(-1, 1, (8, 6)).astype(np.float32)
        oa, *_ = a.step(act[:3])
        ob, *_ = b.step(act)
        np.testing.assert_array_equal(oa, ob[:3])


def test_reset_with_a_seed_starts_the_stream_over():
    env = softarm.ReachEnv(seed=9)
    first, _ = env.reset()
    env.step(np.ones(6))
    again, _ = env.reset(seed=9)
    np.testing.assert_array_equal(first, again)
    other, _ = env.reset(seed=10)
    assert not np.array_equal(first, other)
    v = softarm.VectorReachEnv(4)
    o1, _ = v.reset(seed=2)
    o2, _ = v.reset(seed=2)
    np.testing.assert_array_equal(o1, o2)


def test_reset_options_fix_the_target_and_start():
    env = softarm.ReachEnv()
    obs, info = env.reset(options={"target": (162, 72, 307)})
    np.testing.assert_allclose(info["target"], (162, 72, 307))
    np.testing.assert_allclose(info["tip"], softarm.fk([160] * 6))
    start = [150, 170, 160, 180, 140, 165]
    obs, info = env.reset(options={"target": (10, 20, 300), "lengths": start})
    np.testing.assert_allclose(env.lengths[0], start)
    np.testing.assert_allclose(info["tip"], softarm.fk(start), atol=1e-9)
    with pytest.raises(ValueError, match="unknown key 'targt'"):
        env.reset(options={"targt": (1, 2, 3)})


def test_spaces_are_gymnasium_boxes():
    env = softarm.ReachEnv(preset="default")
    assert env.action_space.shape == (6,) and env.action_space.dtype == np.float32
    assert np.all(env.action_space.low == -1) and np.all(env.action_space.high == 1)
    assert env.observation_space.shape == (env.obs_dim,)
    obs, _ = env.reset(seed=1)
    assert env.observation_space.contains(obs)
    a = env.action_space.sample()
    assert env.action_space.contains(a)
    assert not env.action_space.contains(np.full(6, 2, np.float32))
    v = softarm.VectorReachEnv(16, preset="paper")
    assert v.action_space.shape == (16, 6)
    assert v.observation_space.shape == (16, 9) and v.single_observation_space.shape == (9,)
    assert v.observation_blocks == ["error", "previous_action"]
    for _ in range(3):
        obs, *_ = v.step(v.action_space.sample())
        assert v.observation_space.contains(obs)


def test_bad_actions_raise_and_change_nothing(cpp_trace):
    cpp = cpp_trace(2, 3, 5, {"preset": "default"})
    env = softarm.VectorReachEnv(2, seed=5)
    env.reset()
    bad = cpp.actions[0].copy()
    bad[1, 3] = np.nan
    with pytest.raises(ValueError, match="actions: value 9 is not finite"):
        env.step(bad)
    with pytest.raises(ValueError, match=r"actions: expected shape \(2, 6\), got \(2, 5\)"):
        env.step(np.zeros((2, 5)))
    obs, *_ = env.step(cpp.actions[0])  # the refused steps were not applied
    np.testing.assert_array_equal(obs, cpp.obs[0])
    single = softarm.ReachEnv()
    single.reset()
    with pytest.raises(ValueError, match="action: value 0 is not finite"):
        single.step([np.inf, 0, 0, 0, 0, 0])
    with pytest.raises(ValueError, match=r"action: expected shape \(6,\)"):
        single.step(np.zeros((1, 6)))


def test_bad_configuration_raises_the_loader_message(softarm_bin, tmp_path):
    from conftest import run
    bad = tmp_path / "bad.conf"
    bad.write_text("env.max_steps = 20\nenv.max_stepz = 3\n")
    with pytest.raises(softarm.ConfigError) as e:
        softarm.VectorReachEnv(4, config=bad)
    assert str(e.value).startswith(f"{bad}:2: unknown config key 'env.max_stepz'")
    assert "did you mean 'env.max_steps'" in str(e.value)
    cli = run([softarm_bin, "config", "--config", str(bad)], check=False)
    assert cli.returncode == 2 and str(e.value) in cli.stderr
    with pytest.raises(softarm.ConfigError, match="did you mean 'env.max_steps'"):
        softarm.VectorReachEnv(4, overrides={"env.max_stepz": 3})
    with pytest.raises(softarm.ConfigError, match="env.max_steps"):
        softarm.ReachEnv(overrides={"env.max_steps": 0})
    with pytest.raises(softarm.ConfigError, match="nope"):
        softarm.ReachEnv(preset="nope")
    with pytest.raises(ValueError, match="num_envs"):
        softarm.VectorReachEnv(0)


def test_threads_step_their_own_envs_and_may_share_one():
    import threading
    actions = np.random.default_rng(3).uniform(-1, 1, (40, 256, 6)).astype(np.float32)

    def roll(env, out):
        env.reset()
        for a in actions:
            obs, *_ = env.step(a)
        out.append(obs)

    want = []
    for s in (1, 2):
        roll(softarm.VectorReachEnv(256, seed=s), want)
    got = [[], []]
    threads = [threading.Thread(target=roll, args=(softarm.VectorReachEnv(256, seed=s), got[i]))
               for i, s in enumerate((1, 2))]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    np.testing.assert_array_equal(got[0][0], want[0])
    np.testing.assert_array_equal(got[1][0], want[1])
    shared, outs = softarm.VectorReachEnv(256, seed=1), [[], []]
    shared.reset()
    threads = [threading.Thread(target=lambda o=o: [o.append(shared.step(a)[0]) for a in actions])
               for o in outs]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(outs[0]) == len(outs[1]) == len(actions)  # serialised, never torn
    arm = shared.arm
    assert np.all(shared.lengths >= arm.min_length_mm) and np.all(shared.lengths <= arm.max_length_mm)


def test_distances_are_the_tips_distances_to_their_targets():
    # Fixed targets: a moving one has moved on after the step (the reward's target is the
    # one the action was chosen for).
    env = softarm.VectorReachEnv(32, seed=6, overrides={"env.task.moving_fraction": 0})
    env.reset()
    _, _, term, trunc, _ = env.step(np.full((32, 6), 0.5, np.float32))
    live = ~(term | trunc)
    assert live.sum() > 0
    want = np.linalg.norm(env.target - env.tip, axis=1)
    np.testing.assert_allclose(env.distances[live], want[live], rtol=1e-12)


def test_a_batched_step_releases_the_gil():
    # While one thread is inside step() (tens of ms for 131072 envs) another thread runs
    # Python. Were the GIL held, that thread would stall once per step: a gap of about a
    # step between its time stamps (measured: 9-10 such gaps in 10 steps with the GIL
    # held, 1 with it released).
    import threading
    import time
    env = softarm.VectorReachEnv(131072, preset="paper", seed=1)
    env.reset()
    action = np.zeros((131072, 6), np.float32)
    spans, stamps, done = [], [], threading.Event()

    def stepper():
        for _ in range(10):
            t0 = time.perf_counter()
            env.step(action)
            spans.append(time.perf_counter() - t0)
        done.set()

    t = threading.Thread(target=stepper)
    t.start()
    while not done.is_set():
        stamps.append(time.perf_counter())
    t.join()
    stalls = int(np.sum(np.diff(stamps) > np.median(spans) / 2))
    assert stalls <= 4, f"{stalls} stalls of the other thread in {len(spans)} steps"
