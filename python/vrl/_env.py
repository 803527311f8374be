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

    render_mode "rgb_array": render() returns a frame (an H x W x 3 uint8 array) of the track
    with its failure limits, the hand's commanded position (a tick), the cart (the hand as
    measured) and the pole, from the observation the learner sees. "human": the live view's
    page (its address in `url`, on 127.0.0.1) shows the environment as it runs, paced to real
    time; render() then returns None.

    get_state() returns the environment's state as bytes and set_state(state) restores it in an
    environment of the same config, bit for bit; restoring replays the calls since the last
    seeded reset, so it takes as long as they did. An environment pickles the same way.
    """

    metadata = {"render_modes": ["rgb_array", "human"], "render_fps": 10}

    def __init__(self, core, render_mode=None):
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']} or None (got {render_mode!r})")
        self.render_mode = render_mode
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
        # one frame a decision
        self.metadata = dict(self.metadata, render_fps=round(1.0 / cfg.decision_dt_s))
        self._scene = core.scene

    @property
    def url(self):
        """The live view's address when render_mode is "human", else None."""
        return self._core.url or None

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

    def render(self):
        if self.render_mode == "rgb_array":
            obs, x_command, _ = self._core.frame()
            return _draw(self._scene, obs, x_command)
        return None

    def get_state(self):
        """The environment's state, as bytes that set_state() of an environment of the same config takes."""
        return self._core.get_state()

    def set_state(self, state):
        """Puts the environment where get_state() found it (ValueError for a state it cannot be)."""
        if not isinstance(state, (bytes, bytearray)):
            raise ValueError(f"state must be the bytes that get_state() returned (got {type(state).__name__})")
        self._core.set_state(bytes(state))
        # the state has its seed: later unseeded resets continue its stream
        self._seeded = True

    def __getstate__(self):
        d = self.__dict__.copy()
        core = d.pop("_core")
        d["_vrl"] = (core.config.toml(), core.get_state())
        return d

    def __setstate__(self, d):
        d = dict(d)
        toml, state = d.pop("_vrl")
        core = _core.EnvCore(_core.config_from_text(toml), human=d.get("render_mode") == "human")
        core.set_state(state)
        self.__dict__.update(d)
        self._core = core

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


def make(env, config=None, set=None, render_mode=None):
    """The environment `vrl learn --env ENV --config CONFIG --set ...` would learn on."""
    if not isinstance(env, str):
        raise ValueError(f"env must be \"sim\", \"virtual\" or \"real\" (got {env!r})")
    if render_mode is not None and render_mode not in Env.metadata["render_modes"]:
        raise ValueError(f"render_mode must be one of {Env.metadata['render_modes']} or None (got {render_mode!r})")
    over = overrides(set) + ["run.env=" + json.dumps(env)]
    cfg = _core.load_config("" if config is None else os.fspath(config), over)
    return Env(_core.EnvCore(cfg, human=render_mode == "human"), render_mode=render_mode)


#: Gymnasium's ids of vrl's environments (registered when vrl is imported with gymnasium present)
GYMNASIUM_IDS = {"vrl/Sim-v0": "sim", "vrl/Virtual-v0": "virtual", "vrl/Real-v0": "real"}


def _make_sim(**kw):
    return make("sim", **kw)


def _make_virtual(**kw):
    return make("virtual", **kw)


def _make_real(**kw):
    return make("real", **kw)


def register_gymnasium():
    """Registers vrl/Sim-v0, vrl/Virtual-v0 and vrl/Real-v0 with gymnasium.make (once).

    gymnasium.make's keyword arguments are make's: config, set and render_mode. Also named as a
    "gymnasium.envs" entry point, which Gymnasium before 1.0 loads by itself; with Gymnasium 1.x,
    import vrl first or name the module in the id: gymnasium.make("vrl:vrl/Real-v0").
    """
    if _gym is None:
        return
    for gid, name in GYMNASIUM_IDS.items():
        if gid not in _gym.registry:
            # the time limit is the environment's own (run.success_steps): no TimeLimit wrapper
            _gym.register(id=gid, entry_point=f"vrl._env:_make_{name}")


# the frame: a fixed size, the track spanning the failure region with a margin
_W, _H = 600, 400


def _segment(img, p, q, width_px, colour):
    """Paints the segment p-q (pixels, (x, y)) width_px wide, within its bounding box."""
    r = width_px / 2.0
    x0, x1 = (max(0, int(np.floor(min(p[0], q[0]) - r))), min(_W, int(np.ceil(max(p[0], q[0]) + r)) + 1))
    y0, y1 = (max(0, int(np.floor(min(p[1], q[1]) - r))), min(_H, int(np.ceil(max(p[1], q[1]) + r)) + 1))
    if x0 >= x1 or y0 >= y1:
        return
    yy, xx = np.mgrid[y0:y1, x0:x1].astype(np.float64)
    d = np.subtract(q, p, dtype=np.float64)
    n2 = float(d @ d) or 1.0
    t = np.clip(((xx - p[0]) * d[0] + (yy - p[1]) * d[1]) / n2, 0.0, 1.0)
    dist2 = (xx - p[0] - t * d[0]) ** 2 + (yy - p[1] - t * d[1]) ** 2
    img[y0:y1, x0:x1][dist2 <= r * r] = colour


def _draw(scene, obs, x_command_m):
    img = np.full((_H, _W, 3), 255, np.uint8)
    x_max = scene["x_max_m"]
    length = scene["pole_length_m"]
    # metres to pixels: the failure region and a tenth more across, the pole's length upward
    scale = min(_W / (2.2 * x_max), 0.7 * _H / length)
    ground = 0.85 * _H

    def px(x_m):
        return _W / 2.0 + x_m * scale

    theta, _, x, _ = (float(v) for v in obs)
    _segment(img, (0, ground), (_W - 1, ground), 2, (120, 120, 120))
    for lim in (-x_max, x_max):
        _segment(img, (px(lim), ground - 14), (px(lim), ground + 14), 3, (200, 60, 60))
    if np.isfinite(x_command_m):
        _segment(img, (px(x_command_m), ground + 8), (px(x_command_m), ground + 22), 3, (40, 120, 220))
    if np.isfinite(x) and np.isfinite(theta):
        cx = px(x)
        # the failure angle on either side
        tmax = np.radians(scene["theta_max_deg"])
        for side in (-1.0, 1.0):
            _segment(img, (cx, ground - 10),
                     (cx + side * 0.5 * length * scale * np.sin(tmax), ground - 10 - 0.5 * length * scale * np.cos(tmax)),
                     1, (200, 60, 60))
        # the cart: the hand as measured
        img[int(ground - 10):int(ground + 4), max(0, int(cx - 18)):max(0, int(cx + 18))] = (60, 60, 60)
        # the pole, theta from upright, positive to +x
        tip = (cx + length * scale * np.sin(theta), ground - 10 - length * scale * np.cos(theta))
        _segment(img, (cx, ground - 10), tip, 6, (230, 150, 30))
    return img
