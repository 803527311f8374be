from os import PathLike
from typing import Any, Union

import pandas as pd

class Run:
    __match_args__ = ("path", "trials", "trace", "summary", "config")
    path: str
    trials: pd.DataFrame
    trace: pd.DataFrame
    summary: dict[str, Any]
    config: dict[str, Any]
    def __init__(self, path: str, trials: pd.DataFrame, trace: pd.DataFrame, summary: dict[str, Any],
                 config: dict[str, Any] = ...) -> None: ...

class Study:
    __match_args__ = ("path", "table", "trials", "summary")
    path: str
    table: pd.DataFrame
    trials: pd.DataFrame
    summary: dict[str, Any]
    def __init__(self, path: str, table: pd.DataFrame, trials: pd.DataFrame, summary: dict[str, Any] = ...) -> None: ...

def load_run(dir: Union[str, PathLike[str]]) -> Run: ...
def load_study(dir: Union[str, PathLike[str]]) -> Study: ...
