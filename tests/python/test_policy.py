"""softarm.Policy and softarm.play against C++ (policy::PolicyController, via
python_env_trace) and the CLI (softarm play)."""

import csv
import io

import numpy as np
import pytest

import softarm
from conftest import run


def cli_play(softarm_bin, *args):
    out = run([softarm_bin, "play", *args]).stdout
    rows = list(csv.DictReader(io.StringIO(out)))
    col = lambda *names: np.array([[float(r[n]) for n in names] for r in rows])
    return {"lengths": col(*[f"l{k}" for k in range(1, 7)]), "tip": col("x", "y", "z"),
            "target": col("target_x", "target_y", "target_z"), "error_mm": col("error")[:, 0],
            "step": col("step")[:, 0]}


@pytest.mark.parametrize("preset", ["default", "paper"])
def test_act_matches_the_cpp_controller(cpp_policy, preset):
    f = cpp_policy(seed=5, overrides={"preset": preset})
    policy = softarm.Policy.load(f)
    obs = np.fromfile(str(f) + ".obs.f32", dtype=np.float32).reshape(64, policy.obs_dim)
    want = np.fromfile(str(f) + ".act.f32", dtype=np.float32).reshape(64, 6)
    got = policy.act(obs)
    assert got.shape == (64, 6) and got.dtype == np.float32
    np.testing.assert_allclose(got, want, atol=1e-6, rtol=0)
    np.testing.assert_allclose(policy.act(obs[7]), want[7], atol=1e-6, rtol=0)
    assert policy.act(obs.reshape(4, 16, -1)).shape == (4, 16, 6)
    assert np.abs(got).max() > 1e-4  # a real forward pass, not zeros


def test_observation_is_the_envs(cpp_policy):
    over = {"env.task.moving_fraction": 0}
    policy = softarm.Policy.load(cpp_policy(seed=2, overrides=over))
    assert policy.observation_blocks[0] == "error" and "lengths" in policy.observation_blocks
    env = softarm.ReachEnv(overrides=over, seed=1)
    env.reset()
    action = np.array([0.5, -0.25, 1, 0, -1, 0.125], np.float32)
    obs, *_ = env.step(action)
    built = policy.observation(env.target[0], env.tip[0], previous_action=action,
                               lengths=env.lengths[0])
    np.testing.assert_allclose(built, obs, atol=1e-6)
    batch = policy.observation(np.stack([env.target[0]] * 3), np.stack([env.tip[0]] * 3),
                               lengths=np.stack([env.lengths[0]] * 3))
    assert batch.shape == (3, policy.obs_dim)
    with pytest.raises(ValueError, match="lengths block"):
        policy.observation(env.target[0], env.tip[0])


def test_play_matches_softarm_play(softarm_bin, cpp_policy):
    f = cpp_policy(seed=3)
    policy = softarm.Policy.load(f)
    got = softarm.play(policy, target=(162, 72, 307), steps=40)
    want = cli_play(softarm_bin, "--policy", str(f), "--target", "162", "72", "307",
                    "--steps", "40")
    assert got["lengths"].shape == (40, 6) and got["step"][0] == 1
    for key in ("lengths", "tip", "target", "error_mm", "step"):
        np.testing.assert_allclose(got[key], want[key], atol=6e-5, rtol=0, err_msg=key)
    # The schedule moves: the policy acted.
    assert np.abs(got["lengths"][-1] - 160).max() > 1e-3
    line = softarm.play(str(f), trajectory="paper_line_1", speed=1.0, settle=5)
    want = cli_play(softarm_bin, "--policy", str(f), "--trajectory", "paper_line_1",
                    "--speed", "1", "--settle", "5")
    np.testing.assert_allclose(line["tip"], want["tip"], atol=6e-5, rtol=0)
    pts = np.array([[100, 50, 320], [101, 50, 320], [102, 50, 320]], float)
    traced = softarm.play(policy, trajectory=pts, settle=0)
    np.testing.assert_allclose(traced["target"], pts)


def test_baseline_play_reaches_the_target(softarm_bin):
    got = softarm.play(baseline=True, target=(162, 72, 307), steps=120)
    assert got["success"] and got["final_error_mm"] < 0.01
    want = cli_play(softarm_bin, "--baseline", "--target", "162", "72", "307", "--steps", "120")
    np.testing.assert_allclose(got["lengths"], want["lengths"], atol=6e-5, rtol=0)


def test_bad_policy_files_raise_the_cli_message(softarm_bin, tmp_path):
    missing = tmp_path / "missing.pb"
    with pytest.raises(FileNotFoundError, match="missing.pb"):
        softarm.Policy.load(missing)
    junk = tmp_path / "junk.pb"
    junk.write_bytes(b"not a policy file at all, just some bytes")
    with pytest.raises(softarm.FileError) as e:
        softarm.Policy.load(junk)
    cli = run([softarm_bin, "play", "--policy", str(junk), "--target", "1", "2", "300"],
              check=False)
    assert cli.returncode == 1
    assert f"softarm play: --policy: {e.value}" in cli.stderr
    with pytest.raises(ValueError, match="exactly one"):
        softarm.play(baseline=True)
    with pytest.raises(ValueError, match="paper_line_9|trajectory"):
        softarm.play(baseline=True, trajectory="paper_line_9")


def test_policy_rejects_bad_observations(cpp_policy):
    policy = softarm.Policy.load(cpp_policy(seed=1, overrides={"preset": "paper"}))
    assert policy.obs_dim == 9 and policy.report is None and policy.run_id == "python-test"
    with pytest.raises(ValueError, match=r"obs: expected shape \(\.\.\., 9\)"):
        policy.act(np.zeros(8, np.float32))
    with pytest.raises(ValueError, match="not finite"):
        policy.act(np.full(9, np.nan, np.float32))
