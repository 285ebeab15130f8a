"""Tests of vision_motion._compiled: lazy loading of the numba kernels."""
import pytest

from vision_motion._compiled import compiled


@pytest.mark.parametrize("module, name", [("correspondence._kernel", "solve_local"), ("tracking._kernel", "measure_windows"),
                                          ("tracking._kernel", "judge_and_update"), ("tracking._kernel", "coarse_peaks")])
def test_compiled_returns_the_kernel_function(module, name):
    import importlib

    fn = compiled(module, name)
    assert fn is getattr(importlib.import_module(f"vision_motion.{module}"), name)
    assert compiled(module, name) is fn  # loaded once


def test_missing_kernel_module_falls_back_to_none():
    assert compiled("_no_such_kernel", "solve") is None
