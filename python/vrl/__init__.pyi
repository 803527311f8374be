from typing import Any, Callable, Optional, Union

import numpy as np
import numpy.typing as npt

from . import _core
from ._env import GYMNASIUM_IDS as GYMNASIUM_IDS, Box as Box, Env as Env, _Overrides, _StrPath, make as make
from ._env import register_gymnasium as register_gymnasium
from ._runs import Run as Run, Study as Study, load_run as load_run, load_study as load_study

__version__: str
__all__ = ["__version__", "GYMNASIUM_IDS", "Box", "Env", "Model", "Run", "Study", "learn", "load_run", "load_study",
           "make", "register_gymnasium"]

def learn(env: Optional[str] = None, seed: Optional[int] = None, config: Optional[_StrPath] = None,
          set: _Overrides = None, max_trials: Optional[int] = None, init: Optional[_StrPath] = None,
          out: Optional[_StrPath] = None, force: bool = False,
          callback: Optional[Callable[[dict[str, Any]], object]] = None) -> dict[str, Any]: ...

class Model:
    def __init__(self, core: _core.ModelCore) -> None: ...
    @classmethod
    def load(cls, path: _StrPath, config: Optional[_StrPath] = None, set: _Overrides = None) -> "Model": ...
    def value(self, states: npt.ArrayLike) -> Union[float, npt.NDArray[np.float64]]: ...
    def action(self, states: npt.ArrayLike) -> Union[float, npt.NDArray[np.float64]]: ...
    @property
    def units(self) -> int: ...
    @property
    def centres(self) -> npt.NDArray[np.float64]: ...
    @property
    def critic_weights(self) -> npt.NDArray[np.float64]: ...
    @property
    def actor_weights(self) -> npt.NDArray[np.float64]: ...
    @property
    def mu(self) -> tuple[float, float, float, float]: ...
    @property
    def header(self) -> dict[str, Any]: ...
