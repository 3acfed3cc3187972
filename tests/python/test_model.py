"""softarm.fk / ik / jacobian / Arm against the C++ model and the CLI (softarm fk, ik)."""

import numpy as np
import pytest

import softarm
from conftest import run


def cli_tip(softarm_bin, lengths, *extra):
    out = run([softarm_bin, "fk", *extra] + [repr(float(x)) for x in lengths]).stdout
    line = next(l for l in out.splitlines() if l.startswith("tip_mm="))
    return np.array([float(x) for x in line.split("=")[1].split()])


def test_straight_arm_tip_is_on_the_axis():
    np.testing.assert_allclose(softarm.fk([160] * 6), [0, 0, 340], atol=1e-9)


def test_fk_matches_the_cli_and_batches(softarm_bin):
    rng = np.random.default_rng(1)
    lengths = rng.uniform(130, 190, size=(4, 3, 6))
    tips = softarm.fk(lengths)
    assert tips.shape == (4, 3, 3)
    for idx in [(0, 0), (2, 1), (3, 2)]:
        np.testing.assert_allclose(tips[idx], softarm.fk(lengths[idx]), atol=0)
        np.testing.assert_allclose(tips[idx], cli_tip(softarm_bin, lengths[idx]), atol=6e-4)


def test_jacobian_matches_finite_differences():
    l = np.array([150.0, 170, 160, 180, 140, 165])
    j = softarm.jacobian(l)
    assert j.shape == (3, 6)
    h = 1e-5
    fd = np.stack([(softarm.fk(l + h * e) - softarm.fk(l - h * e)) / (2 * h)
                   for e in np.eye(6)], axis=1)
    np.testing.assert_allclose(j, fd, atol=1e-6)
    assert softarm.jacobian(np.stack([l, l])).shape == (2, 3, 6)


def test_ik_reaches_reachable_targets_and_reports_unreachable_ones():
    r = softarm.ik([162, 72, 307])
    assert r["reached"] and r["error_mm"] < 1e-3
    np.testing.assert_allclose(softarm.fk(r["lengths"]), [162, 72, 307], atol=1e-3)
    far = softarm.ik([0, 0, 1000])
    assert not far["reached"] and far["error_mm"] > 100
    batch = softarm.ik(np.array([[162, 72, 307], [0, 0, 1000]]))
    assert batch["lengths"].shape == (2, 6)
    assert list(batch["reached"]) == [True, False]
    arm = softarm.Arm()
    assert np.all(batch["lengths"] >= arm.min_length_mm)
    assert np.all(batch["lengths"] <= arm.max_length_mm)


def test_arm_from_config_is_the_cli_arm(softarm_bin, tmp_path):
    conf = tmp_path / "arm.conf"
    conf.write_text("arm.chamber_radius_mm = 22\narm.connector_mm = 25\n")
    arm = softarm.Arm.from_config(conf)
    l = [150, 170, 160, 180, 140, 165]
    assert arm.params["arm.chamber_radius_mm"] == "22"
    assert not np.allclose(arm.fk(l), softarm.fk(l))
    np.testing.assert_allclose(arm.fk(l), cli_tip(softarm_bin, l, "--config", str(conf)),
                               atol=6e-4)


def test_bad_input_raises_clear_errors(softarm_bin, tmp_path):
    with pytest.raises(ValueError, match=r"lengths: expected shape \(\.\.\., 6\), got \(5,\)"):
        softarm.fk([160] * 5)
    with pytest.raises(ValueError, match="not finite"):
        softarm.fk([160, 160, np.nan, 160, 160, 160])
    with pytest.raises(ValueError, match="target"):
        softarm.ik([1, 2])
    bad = tmp_path / "bad.conf"
    bad.write_text("arm.chamber_radius = 22\n")
    with pytest.raises(softarm.ConfigError) as e:
        softarm.Arm.from_config(bad)
    cli = run([softarm_bin, "fk", "--config", str(bad)] + ["160"] * 6, check=False)
    assert cli.returncode == 2
    assert "did you mean 'arm.chamber_radius" in str(e.value)
    assert str(e.value) in cli.stderr
    missing = tmp_path / "missing.conf"
    with pytest.raises(softarm.ConfigError) as e:
        softarm.Arm.from_config(missing)
    assert str(e.value) in run([softarm_bin, "fk", "--config", str(missing)] + ["160"] * 6,
                               check=False).stderr
    with pytest.raises(softarm.ConfigError, match="arm.min_length_mm"):
        softarm.Arm(softarm.Config(overrides={"arm.min_length_mm": -5}))


def test_config_reads_every_key_as_softarm_config_prints_it(softarm_bin):
    c = softarm.Config(preset="paper", overrides={"env.max_steps": 77, "arm.connector_mm": 21.5,
                                                  "env.hold": True})
    assert c["env.max_steps"] == "77" and c["arm.connector_mm"] == "21.5"
    assert c["env.hold"] == "true" and "env.max_steps" in c
    want = run([softarm_bin, "config", "--preset", "paper", "--env.max_steps", "77",
                "--arm.connector_mm", "21.5", "--env.hold", "true"]).stdout
    assert c.dump() == want
    with pytest.raises(KeyError, match="did you mean 'env.max_steps'"):
        c["env.max_stepz"]


def test_keys_added_in_cpp_flow_through_unchanged(softarm_bin):
    # The actuation.* keys (libs/actuation) have no binding of their own: the loader
    # brings them, as it will bring any key added later.
    key = "actuation.hysteresis_operators"
    if key not in softarm.Config():
        pytest.skip(f"this build has no {key} (the actuation keys are not merged)")
    c = softarm.Config(overrides={key: 3})
    assert c[key] == "3"
    assert c.dump() == run([softarm_bin, "config", f"--{key}", "3"]).stdout
    env = softarm.VectorReachEnv(2, config=c)
    assert env.reset()[0].shape == (2, env.obs_dim)
    with pytest.raises(softarm.ConfigError, match=key):
        softarm.ReachEnv(overrides={key: 0})


def test_actuator_is_the_actuation_model_of_the_config():
    if not hasattr(softarm, "Actuator"):
        pytest.skip("this build has no actuation model (libs/actuation not merged)")
    ideal = softarm.Actuator()
    assert ideal.ideal
    ideal.rest([160] * 6)
    np.testing.assert_allclose(ideal.step([161] * 6), 161)
    late = softarm.Actuator(softarm.Config(overrides={"actuation.dead_time_steps": 2}))
    assert not late.ideal and late.horizon_steps == 3
    late.rest([160] * 6)
    out = late.step(np.full((6, 6), 161.0))
    assert out.shape == (6, 6)
    assert out[0, 0] == 160  # the command is still in the dead time
    np.testing.assert_allclose(out[-1], 161, atol=1e-9)
    np.testing.assert_allclose(late.static_command(late.lengths), late.lengths, atol=1e-9)
    with pytest.raises(ValueError, match=r"commands: expected shape \(6,\) or \(T, 6\)"):
        late.step(np.zeros((2, 5)))
    with pytest.raises(softarm.ConfigError, match="actuation.map_gain"):
        softarm.Actuator(softarm.Config(overrides={"actuation.map_gain": 0.1}))
