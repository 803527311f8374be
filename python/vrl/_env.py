"""vrl.make: vrl's environments with the Gymnasium API, with or without gymnasium installed."""

import json
import math
import os

import numpy as np

from . import _core

try:  # the real base class and spaces where gymnasium is present, so that its tools accept them
    import gymnasium as _gym
except ImportError:
    _gym = None


class Box:
    """A box of float64 values, the part of gymnasium.spaces.Box that vrl's spaces use."""

    def __init__(self, low, high, shape, dtype=np.float64):
        self.shape = tuple(shape)
        self.dtype = np.dtype(dtype)
        self.low = np.broadcast_to(np.asarray(low, self.dtype), self.shape).copy()
        self.high = np.broadcast_to(np.asarray(high, self.dtype), self.shape).copy()
        self._rng = np.random.default_rng()

    def seed(self, seed=None):
        self._rng = np.random.default_rng(seed)
        return [seed]

    def sample(self):
        # bounded dimensions uniformly, unbounded ones as gymnasium does (a normal draw)
        low, high = self.low, self.high
        finite = np.isfinite(low) & np.isfinite(high)
        out = self._rng.normal(size=self.shape)
        out[finite] = self._rng.uniform(low[finite], high[finite])
        return out.astype(self.dtype)

    def contains(self, x):
        x = np.asarray(x)
        return (x.shape == self.shape and np.can_cast(x.dtype, self.dtype) and
                bool(np.all(x >= self.low)) and bool(np.all(x <= self.high)))

    __contains__ = contains

    def __repr__(self):
        return f"Box({self.low}, {self.high}, {self.shape}, {self.dtype})"


def _box(low, high, shape):
    if _gym is not None:
        return _gym.spaces.Box(low=np.asarray(low, np.float64), high=np.asarray(high, np.float64),
                               shape=shape, dtype=np.float64)
    return Box(low, high, shape)


_Base = _gym.Env if _gym is not None else object


class Env(_Base):
    """One of vrl's environments ("sim", "virtual", "real") with the Gymnasium API.

    Observations are (theta rad, theta_dot rad/s, x m, x_dot m/s) as the learner sees them
    (the real task's are the tracker's estimates); the action is the paper's move u in m,
    within learner.u_bias_m -/+ learner.u_max_m. `terminated` is a failure (the pendulum or the
    hand left the failure region; reward.failure), `truncated` the time limit of a success
    (run.success_steps control steps held; reward.alive before), or a void trial (a sensor
    fault; info["fault"] says why). info holds the hand's commanded and measured position at
    the end of the decision (x_command_m, x_measured_m), its time t_s and the control steps run.

    reset(seed=s) rebuilds the environment seeded as the first trial of `vrl learn --seed s`;
    a first reset without a seed draws one from fresh entropy, as Gymnasium's environments do
    (so that the copies in a vector environment differ), and says which in info["seed"]; later
    unseeded resets continue its stream.
    """

    metadata = {"render_modes": []}
    render_mode = None

    def __init__(self, core):
        self._core = core
        self._seeded = False
        cfg = core.config
        self.name = cfg.env
        self.control_dt_s = cfg.control_dt_s
        self.decision_dt_s = cfg.decision_dt_s
        self.success_steps = cfg.success_steps
        inf = math.inf
        self.observation_space = _box([-inf] * 4, [inf] * 4, (4,))
        self.action_space = _box([core.u_low], [core.u_high], (1,))

    def reset(self, *, seed=None, options=None):
        if seed is not None and (isinstance(seed, bool) or not isinstance(seed, (int, np.integer))):
            raise ValueError(f"seed must be a whole number (got {seed!r})")
        if seed is not None and not 0 <= seed <= 2**63 - 1:
            raise ValueError(f"seed must be in [0, {2**63 - 1}] (got {seed})")
        if _gym is not None:
            super().reset(seed=seed)  # gymnasium's np_random, which its checker inspects
        if options:
            raise ValueError(f"reset options are not supported (got {sorted(options)})")
        drawn = None
        if seed is None and not self._seeded:
            drawn = seed = int(np.random.SeedSequence().entropy % 2**63)
        if seed is not None:
            self._seeded = True
        obs, info = self._core.reset(None if seed is None else int(seed))
        if drawn is not None:
            info["seed"] = drawn
        return obs, info

    def step(self, action):
        return self._core.step(action)

    def close(self):
        self._core.close()

    def __repr__(self):
        return f"vrl.Env({self.name!r})"


def overrides(set_):
    """--set values from a list of "key=value" strings, one such string, or a dict."""
    if set_ is None:
        return []
    if isinstance(set_, str):
        return [set_]
    if isinstance(set_, dict):
        return [f"{k}={_toml_value(v)}" for k, v in set_.items()]
    out = list(set_)
    for s in out:
        if not isinstance(s, str):
            raise ValueError(f"set: expected 'key=value' strings or a dict (got {s!r})")
    return out


def _toml_value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return json.dumps(v)  # a TOML basic string
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        return repr(float(v))  # round-trips; nan and inf are refused by vrl's check
    raise ValueError(f"set: cannot write {v!r} as a TOML value")


def make(env, config=None, set=None):
    """The environment `vrl learn --env ENV --config CONFIG --set ...` would learn on."""
    if not isinstance(env, str):
        raise ValueError(f"env must be \"sim\", \"virtual\" or \"real\" (got {env!r})")
    over = overrides(set) + ["run.env=" + json.dumps(env)]
    cfg = _core.load_config("" if config is None else os.fspath(config), over)
    return Env(_core.EnvCore(cfg))
