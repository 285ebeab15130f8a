"""Tests of vision_motion._compiled: lazy loading of the kernels (the ahead-of-time build: tests/test_aot.py)."""
import pytest

from vision_motion._compiled import AheadOfTime, bind, clear_caches, compiled, find_build

KERNELS = [("correspondence._kernel", "solve_local"), ("tracking._kernel", "measure_windows"),
           ("tracking._kernel", "judge_and_update"), ("tracking._kernel", "coarse_peaks"), ("symmetry._kernel", "delay_residual")]


@pytest.fixture
def fresh_compiled():
    """compiled()'s caches emptied before and after (the test switches the build on or off)."""
    clear_caches()
    yield
    clear_caches()


@pytest.mark.parametrize("module, name", KERNELS)
def test_compiled_returns_the_jit_kernel_without_a_build(module, name, monkeypatch, fresh_compiled):
    import importlib

    monkeypatch.setenv("VISION_MOTION_AOT", "off")
    fn = compiled(module, name)
    assert fn is getattr(importlib.import_module(f"vision_motion.{module}"), name)
    assert compiled(module, name) is fn  # loaded once


@pytest.mark.parametrize("module, name", KERNELS)
def test_compiled_returns_the_build_when_there_is_one(module, name, fresh_compiled):
    if find_build(module) is None:
        pytest.skip(f"no ahead-of-time build of {module} (make builds it)")
    fn = compiled(module, name)
    assert isinstance(fn, AheadOfTime) and fn.by_key and fn.name == f"{module}.{name}"
    assert len(fn.signatures) == len(fn.by_key) and all(sig.startswith("(") and " -> " in sig for sig in fn.signatures)
    assert compiled(module, name) is fn


@pytest.mark.parametrize("head", [0, 1, 2])
def test_bind_inserts_the_fixed_arguments_after_head(head):
    """bind(f, fixed, head)(*args) is f(*args[:head], *fixed, *args[head:]) for a kernel that is not a build."""
    def f(*args):
        return args

    assert bind(f, ("x", "y"), head)(1, 2) == (1, 2)[:head] + ("x", "y") + (1, 2)[head:]


def test_bind_of_a_build_looks_up_the_full_argument_types():
    """An AheadOfTime kernel bound: the function of the full key (varying + fixed types), the JIT for an unknown one."""
    import numpy as np

    from vision_motion._compiled import arg_key

    fixed = np.zeros(3)
    exported, jitted = [], []
    key = (arg_key(1.0), arg_key(fixed), arg_key(True))
    kernel = AheadOfTime("t.f", {key: lambda *a: exported.append(a) or "built"},
                         lambda: (lambda *a: jitted.append(a) or "jit"))
    call = bind(kernel, (fixed,), head=1)
    assert call(2.0, False) == "built" and exported == [(2.0, fixed, False)]
    assert call(2, False) == "jit" and jitted == [(2, fixed, False)]  # an int: not the built float64


def test_missing_kernel_module_falls_back_to_none():
    assert compiled("_no_such_kernel", "solve") is None


def test_numba_cache_dir_follows_the_package_cache(monkeypatch, tmp_path):
    from vision_motion import _compiled

    monkeypatch.setenv("VISION_MOTION_CACHE_DIR", str(tmp_path))
    assert _compiled.numba_cache_dir() == tmp_path / "numba"
    monkeypatch.setenv("VISION_MOTION_CACHE_DIR", "off")
    assert _compiled.numba_cache_dir() is None
    monkeypatch.delenv("VISION_MOTION_CACHE_DIR")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert _compiled.numba_cache_dir() == tmp_path / "vision_motion" / "numba"


def test_numba_cache_dir_is_set_before_numba_loads_unless_the_user_set_it(tmp_path):
    import subprocess
    import sys

    code = ("import os, sys; from vision_motion._compiled import compiled; compiled('correspondence._kernel', 'solve_local'); "
            "import numba; print(os.environ.get('NUMBA_CACHE_DIR')); print(numba.config.CACHE_DIR)")
    env = {k: v for k, v in __import__("os").environ.items() if k != "NUMBA_CACHE_DIR"}
    env["VISION_MOTION_CACHE_DIR"] = str(tmp_path)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, env=env).stdout.split()
    assert out == [str(tmp_path / "numba")] * 2
    env["NUMBA_CACHE_DIR"] = str(tmp_path / "mine")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, env=env).stdout.split()
    assert out == [str(tmp_path / "mine")] * 2


def test_blas_threads_limits_and_restores(monkeypatch):
    import os

    import numpy  # noqa: F401 - a loaded BLAS: limited through threadpoolctl
    from threadpoolctl import threadpool_info

    from vision_motion._threads import BLAS_ENV, blas_threads

    for var in BLAS_ENV:
        monkeypatch.delenv(var, raising=False)
    before = [p["num_threads"] for p in threadpool_info() if p["user_api"] == "blas"]
    with blas_threads(1):
        assert all(p["num_threads"] == 1 for p in threadpool_info() if p["user_api"] == "blas")
        assert os.environ["OPENBLAS_NUM_THREADS"] == "1" and "OMP_NUM_THREADS" not in os.environ
    assert [p["num_threads"] for p in threadpool_info() if p["user_api"] == "blas"] == before
    assert "OPENBLAS_NUM_THREADS" not in os.environ
    monkeypatch.setenv("OMP_NUM_THREADS", "2")  # the user's own setting wins
    with blas_threads(1):
        assert "OPENBLAS_NUM_THREADS" not in os.environ
