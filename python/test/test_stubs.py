"""The package's type stubs (.pyi, py.typed) against the built module, by mypy's stubtest."""

import os
import pathlib
import subprocess
import sys

import pytest

import vrl

pytest.importorskip("mypy", reason="Debian's python3-mypy is not installed (scripts/setup.sh installs it)")
HERE = pathlib.Path(__file__).resolve().parent
PACKAGE = pathlib.Path(vrl.__file__).resolve().parent


def mypy(tmp_path, *args):
    cfg = tmp_path / "mypy.ini"
    # pandas has no stubs in Debian
    cfg.write_text("[mypy]\nignore_missing_imports = True\n")
    env = dict(os.environ, PYTHONPATH=str(PACKAGE.parent), MYPY_CACHE_DIR=str(tmp_path / "cache"))
    return subprocess.run([sys.executable, "-m", *args, "--config-file" if args[0] == "mypy" else "--mypy-config-file", str(cfg)],
                          capture_output=True, text=True, env=env, cwd=tmp_path, timeout=300)


def test_the_stubs_match_the_module(tmp_path):
    assert (PACKAGE / "py.typed").exists()
    r = mypy(tmp_path, "mypy.stubtest", "vrl", "--allowlist", str(HERE.parent / "stubtest-allowlist.txt"))
    assert r.returncode == 0, r.stdout + r.stderr


def test_a_user_program_is_checked_against_them(tmp_path):
    good = tmp_path / "good.py"
    good.write_text("import vrl\n"
                    "env = vrl.make('sim', render_mode='rgb_array')\n"
                    "obs, info = env.reset(seed=1)\n"
                    "obs, reward, terminated, truncated, info = env.step([0.0])\n"
                    "total: float = reward + 1.0\n"
                    "state: bytes = env.get_state()\n"
                    "s: dict = vrl.learn(env='sim', out='runs/x')\n")
    r = mypy(tmp_path, "mypy", str(good))
    assert r.returncode == 0, r.stdout + r.stderr
    bad = tmp_path / "bad.py"
    bad.write_text("import vrl\n"
                   "env = vrl.make(3)\n"
                   "name: int = vrl.__version__\n")
    r = mypy(tmp_path, "mypy", str(bad))
    assert r.returncode == 1
    assert 'Argument 1 to "make" has incompatible type "int"' in r.stdout
    assert 'Incompatible types in assignment (expression has type "str", variable has type "int")' in r.stdout
