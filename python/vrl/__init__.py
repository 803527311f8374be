"""vrl from Python: the environments with the Gymnasium API, the learner, run folders as DataFrames.

    import vrl
    env = vrl.make("sim")
    obs, info = env.reset(seed=1)
    obs, reward, terminated, truncated, info = env.step([0.01])
    summary = vrl.learn(env="sim", seed=1, max_trials=50, out="runs/s1")
    model = vrl.Model.load("runs/s1/model.vrlm", config="runs/s1/config.toml")
    trials = vrl.load_run("runs/s1").trials

Errors in vrl's checks surface as ValueError (a bad config, value or model file) or OSError
(a file or folder that cannot be read or written), with vrl's message.
"""

import json as _json
import os as _os

import numpy as _np
import warnings as _warnings

from . import _core
from . import _env
from ._env import Box, Env, make, overrides as _overrides, register_gymnasium

#: vrl's version, as `vrl --version` gives it (the release and the commit it was built from)
__version__ = _core.__version__
#: Gymnasium's ids of vrl's environments, each with the env it makes (registered on import where gymnasium is installed)
GYMNASIUM_IDS = _env.GYMNASIUM_IDS
from ._runs import Run, Study, load_run, load_study

__all__ = ["__version__", "GYMNASIUM_IDS", "Box", "Env", "Model", "Run", "Study", "learn", "load_run", "load_study",
           "make", "register_gymnasium"]

register_gymnasium()


def learn(env=None, seed=None, config=None, set=None, max_trials=None, init=None, out=None,
          force=False, callback=None, learner=None):
    """Runs `vrl learn` in this process and returns its summary.json as a dict.

    The arguments are the command's options (--env, --seed, --config, --set, --max-trials,
    --init, --out, --force, --learner) and the run folder holds the same files, byte for byte but
    summary.json's wall_s. `callback(row)` is called after every trial with that trial's
    trials.csv row as a dict (trial, steps, hold_s, units_critic, units_actor, success, end);
    an exception it raises ends the run after that trial, files complete, and is raised
    then. Ctrl-C ends the run after the current trial (a second one at once, as the CLI).
    """
    if out is None:
        raise ValueError("out: the run folder is required")
    over = _overrides(set)
    # in the CLI's order: the --set values, then the options that override them
    if env is not None:
        over.append("run.env=" + _json.dumps(str(env)))
    if learner is not None:
        over.append("run.learner=" + _json.dumps(str(learner)))
    if seed is not None:
        over.append("run.seed=" + str(_int_arg("seed", seed, 0)))
    if max_trials is not None:
        over.append("run.max_trials=" + str(_int_arg("max_trials", max_trials, 1)))
    if callback is not None and not callable(callback):
        raise ValueError("callback must be callable (it gets each trial's row as a dict)")
    init = "" if init is None else _os.fspath(init)
    out = _os.fspath(out)
    if init:
        _warn_unconverged(init)
    # summary.json's provenance names the call, as the CLI's names its command line
    call = "vrl.learn(" + ", ".join(f"{k}={v!r}" for k, v in (("env", env), ("seed", seed), ("config", config),
                                                              ("set", set), ("max_trials", max_trials),
                                                              ("init", init), ("out", out), ("learner", learner))
                                 if v is not None) + ")"
    _core.learn(_path(config), over, out, init, bool(force), callback, "python: " + call)
    with open(_os.path.join(out, "summary.json"), encoding="utf-8") as f:
        return _json.load(f)


class Model:
    """A model file (model.vrlm): the critic V(s) and the actor's mean move u(s).

    `kind` names the learner that wrote it ("actor_critic", "linear" or "lqr"); the linear and the
    model-based (lqr) learners' models have their feedback gains (`gains`) and an action, but
    no critic: value() raises ValueError.

    The action needs the learner's learner.u_max_m, learner.u_bias_m and learner.sigmoid,
    which the model file does not hold: pass the run's config (its config.toml) when it
    changed them; the default is the built-in one.
    """

    def __init__(self, core):
        self._core = core

    @classmethod
    def load(cls, path, config=None, set=None):
        cfg = _core.load_config(_path(config), _overrides(set))
        return cls(_core.ModelCore(_os.fspath(path), cfg))

    def value(self, states):
        """V(s) for an (N, 4) array of states (theta rad, theta_dot rad/s, x m, x_dot m/s), or
        a float for one state of shape (4,)."""
        return self._eval(self._core.value, states)

    def action(self, states):
        """The mean action u(s) in m (eq. (8) without exploration noise), for (N, 4) states,
        or a float for one state of shape (4,)."""
        return self._eval(self._core.action, states)

    @staticmethod
    def _eval(f, states):
        a = _np.asarray(states) if not isinstance(states, _np.ndarray) else states
        if a.ndim == 1 and a.shape == (4,):
            return float(f(a.reshape(1, 4))[0])
        return f(states)

    @property
    def kind(self):
        return self._core.kind

    @property
    def gains(self):
        """The gains of the normalised state (mu * s): u / u_max = clip(k . mu s) for "linear",
        clip(-k . mu s) for "lqr"; zeros for the actor-critic's."""
        return self._core.gains

    @property
    def units(self):
        return self._core.units

    @property
    def centres(self):
        return self._core.centres

    @property
    def critic_weights(self):
        return self._core.critic_weights

    @property
    def actor_weights(self):
        return self._core.actor_weights

    @property
    def mu(self):
        return tuple(self._core.mu)

    @property
    def header(self):
        """The file's JSON header as a dict, provenance included."""
        return _json.loads(self._core.header)

    def __repr__(self):
        return f"vrl.Model({self.units} units)"


def _path(p):
    return "" if p is None else _os.fspath(p)


def _int_arg(name, v, lo):
    if isinstance(v, bool) or not isinstance(v, int):
        raise ValueError(f"{name} must be a whole number (got {v!r})")
    if v < lo or v > 2**63 - 1:
        raise ValueError(f"{name} must be in [{lo}, {2**63 - 1}] (got {v})")
    return v


def _warn_unconverged(init):
    # the CLI's warning for an initial model whose run never met the stop rule
    try:
        prov = Model.load(init).header.get("provenance", {})
    except (OSError, ValueError):
        return  # the run reports a bad model file itself
    if isinstance(prov, dict) and prov.get("reached") is False:
        _warnings.warn(f"init {init}: that model's run never met the stop rule (it ended after "
                       f"{prov.get('trials', 0)} trials); learning continues from a model that did "
                       "not converge", stacklevel=3)
