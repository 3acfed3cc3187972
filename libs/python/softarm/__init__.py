"""softarm from Python: the arm model, the reach environment, policies and runs.

    import softarm
    softarm.fk([160] * 6)                       # tip of the straight arm, mm
    env = softarm.ReachEnv(preset="default")    # Gymnasium's reset/step, no gymnasium needed
    obs, info = env.reset(seed=1)
    policy = softarm.Policy.load("best.pb")
    trace = softarm.play(policy, target=(162, 72, 307))

Everything runs the C++ code the CLI runs (docs/python.md); configurations load as every
softarm process loads them (preset, then the file, then overrides), so any key of
`softarm config` works here. Errors are exceptions with the CLI's messages:
softarm.ConfigError (a bad file or key), softarm.FileError (a bad policy or log file),
FileNotFoundError, ValueError (a wrong shape, a NaN).
"""

import numpy as np

from . import _core
from ._core import Actuator, Arm, Config, ConfigError, FileError, Policy, preset_names
from ._runs import read_metrics, read_reports
from ._spaces import Box

__version__ = _core.__version__
for _cls in (Actuator, Arm, Config, ConfigError, FileError, Policy):
    _cls.__module__ = "softarm"

__all__ = [
    "Actuator", "Arm", "Box", "Config", "ConfigError", "FileError", "Policy", "ReachEnv",
    "VectorReachEnv", "config", "evaluate", "fk", "ik", "jacobian", "play", "preset_names",
    "read_metrics", "read_reports",
]


def config(config=None, preset=None, overrides=None):
    """A softarm.Config: `preset` (default, paper), then the file `config`, then `overrides`
    ({"env.max_steps": 100, ...}). A Config passed as `config` is returned as is."""
    if isinstance(config, Config):
        if preset is None and overrides is None:
            return config
        raise ValueError("config: give preset/overrides with a file path, not with a Config")
    return Config(None if config is None else str(config), preset or "", overrides)


_default_arm = None


def _arm():
    global _default_arm
    if _default_arm is None:
        _default_arm = Arm()
    return _default_arm


def fk(lengths):
    """Tip (mm) of the default arm for chamber lengths (mm): (..., 6) -> (..., 3).
    For another arm: softarm.Arm.from_config("arm.conf").fk(lengths)."""
    return _arm().fk(lengths)


def jacobian(lengths):
    """d tip / d lengths of the default arm: (..., 6) -> (..., 3, 6)."""
    return _arm().jacobian(lengths)


def ik(target, start=None, **settings):
    """IK of the default arm (as `softarm ik`): see softarm.Arm.ik."""
    return _arm().ik(target, start, **settings)


class _Spaces:
    def _make_spaces(self, n=None):
        low, high = (np.asarray(b, dtype=np.float32) for b in self._observation_bounds)
        self.single_observation_space = Box(low, high, dtype=np.float32)
        self.single_action_space = Box(-1.0, 1.0, (6,), dtype=np.float32)
        if n is None:
            self.observation_space = self.single_observation_space
            self.action_space = self.single_action_space
        else:
            self.observation_space = Box(np.tile(low, (n, 1)), np.tile(high, (n, 1)),
                                         dtype=np.float32)
            self.action_space = Box(-1.0, 1.0, (n, 6), dtype=np.float32)

    metadata = {"render_modes": []}
    render_mode = None
    spec = None

    @property
    def unwrapped(self):
        return self

    def close(self):
        pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False


class ReachEnv(_core._ReachEnv, _Spaces):
    """The paper's reach MDP for one arm, Gymnasium-style.

    ReachEnv(config=None, preset=None, overrides=None, seed=None): the environment of a
    configuration (env.*, arm.* and every other key; `seed` defaults to rollout.seed).
    reset(seed=None, options=None) -> (obs, info: target, tip, distance_mm, episode);
    options={"target": (x, y, z),
    "lengths": (6,)} starts from those lengths (default straight) at a fixed target.
    step(action) -> (obs, reward, terminated, truncated, info); action: 6 increments in
    [-1, 1]; info: distance_mm, is_success. Call reset() after an episode ends: it draws
    the next episode as the C++ env does, so a seed and actions give the C++ trajectory.
    """

    def __init__(self, config=None, preset=None, overrides=None, seed=None):
        _core._ReachEnv.__init__(self, globals()["config"](config, preset, overrides), seed)
        self._make_spaces()

    def __repr__(self):
        return f"softarm.ReachEnv(obs_dim={self.obs_dim}, seed={self.seed})"


class VectorReachEnv(_core._VectorReachEnv, _Spaces):
    """n reach envs stepped together in C++ (GIL released), Gymnasium's vector API.

    VectorReachEnv(num_envs, config=None, preset=None, overrides=None, seed=None).
    reset(seed=None, options=None) -> (obs (n, obs_dim), info).
    step(actions (n, 6)) -> (obs, rewards (n,), terminated (n,), truncated (n,), info).
    Envs whose episode ended are reset in the same step (Gymnasium's same-step autoreset,
    the C++ Step() + ResetFinished()): obs shows their new episode, and
    info["final_obs"][i] where info["_final_obs"][i] is the observation the episode ended
    in. env.distances: tip-to-target distances after the step. Env i's trajectory
    depends only on (seed, i), never on n.
    """

    def __init__(self, num_envs, config=None, preset=None, overrides=None, seed=None):
        _core._VectorReachEnv.__init__(self, int(num_envs),
                                       globals()["config"](config, preset, overrides), seed)
        self.is_vector_env = True
        self.metadata = {"render_modes": [], "autoreset_mode": "SameStep"}
        self._make_spaces(self.num_envs)

    def __repr__(self):
        return (f"softarm.VectorReachEnv(num_envs={self.num_envs}, obs_dim={self.obs_dim}, "
                f"seed={self.seed})")


def play(policy=None, target=None, trajectory=None, steps=200, speed=None, settle=None,
         start=None, baseline=False, config=None):
    """Runs a policy (a softarm.Policy or a policy file) open loop on its own arm, as
    `softarm play` does, for one target (held `steps` steps) or one trajectory (a name:
    paper_line_1, paper_line_2, circle, helix, at `speed` mm/step after `settle` steps; or
    points (T, 3), one per step, after `settle` steps at the first). baseline=True runs the
    IK baseline instead (on the policy's arm, else config's, else the default one).

    Returns a dict: step (T,), lengths (T, 6), tip (T, 3), target (T, 3), error_mm (T,)
    (one row per step, after the step's action: the rows of `softarm play`'s CSV), and
    success, steps_to_reach, final_error_mm, steady_state_error_mm, mean_error_mm,
    max_error_mm.
    """
    if target is not None and not isinstance(target, np.ndarray):
        target = np.asarray(target, dtype=np.float64)
    if config is not None and not isinstance(config, Config):
        config = globals()["config"](config)
    return _core._play(policy, target, trajectory, int(steps), speed, settle, start,
                       bool(baseline), config)


def evaluate(policy=None, config=None, preset=None, overrides=None, baseline=False):
    """Scores a policy on the evaluator's suite (the evaluator.* keys of the
    configuration), tasks the IK baseline cannot do left out, as the evaluator does.
    Returns the report as a dict (score, position_success_rate, steady_state_*_mm,
    tracking_*_mm, tasks as columns, ...). baseline=True scores the IK baseline."""
    return _core._evaluate(policy, globals()["config"](config, preset, overrides),
                           bool(baseline))
