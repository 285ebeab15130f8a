"""scripts/measure_run_kinematics.py: its measures read the walker's known gait, and its fit recovers known coefficients."""
import importlib.util
from pathlib import Path

import numpy as np
import pytest

from vision_motion import walker as W

SCRIPTS = Path(__file__).resolve().parents[1] / "scripts"
SHARED = Path(__file__).resolve().parents[1].parent / "shared"


@pytest.fixture(scope="module")
def mk():
    spec = importlib.util.spec_from_file_location("measure_run_kinematics_under_test", SCRIPTS / "measure_run_kinematics.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_kinematics_read_the_walkers_own_angles(mk):
    for style in ("walk", "run"):
        p = W.sample_params(style)
        k = mk.kinematics(W.simulate_walker(style, cycles=4.0, fps=60.0, params=p).joints3d, 60.0)
        co = W.COEFFICIENTS[style]
        assert k["cadence"] == pytest.approx(p.cadence_hz, rel=0.03)
        assert k["elbow"] == pytest.approx(co["elbow_flexion"][0], abs=0.5)  # a 3-D angle: the constant term
        assert k["trunk_lean"] == pytest.approx(co["trunk_lean"][0], abs=0.5)
        assert k["leg"] == pytest.approx(p.thigh + p.shank, rel=0.02)
        assert k["stride"] == pytest.approx(p.stride_m / k["leg"], rel=0.05)
    walk = mk.kinematics(W.simulate_walker("walk", cycles=4.0, fps=60.0).joints3d, 60.0)
    run = mk.kinematics(W.simulate_walker("run", cycles=4.0, fps=60.0).joints3d, 60.0)
    assert run["knee_max"] > walk["knee_max"] + 30 and run["flight"] > walk["flight"] + 0.05 and run["duty"] < walk["duty"]


def test_fit_walker_recovers_a_known_blend(mk):
    """The target: the walker's own curves at run_blend 0.5 on the ankle's phase. The fitted walker must show the same
    curves on that phase, and its coefficients must be the blend's up to one shift of phase shared by every curve (the
    ankle's phase cannot place the heel strike); the package's anchor is left as shipped."""
    shipped = {k: tuple(v) for k, v in W.COEFFICIENTS["run_real"].items()}
    target = mk.fourier_fit(W.simulate_walker("run", cycles=4.0, fps=60.0, params=W.sample_params("run", run_blend=0.5)).joints3d, 60.0)
    fitted = mk.fit_walker(target, 60.0)
    assert {k: tuple(v) for k, v in W.COEFFICIENTS["run_real"].items()} == shipped
    want = {name: 0.5 * np.array(W.COEFFICIENTS["run"][name]) + 0.5 * np.array(W.COEFFICIENTS["run_real"][name]) for name in mk.FIT_JOINTS}
    shift = mk._phase_offset(want["hip_flexion"], fitted["hip_flexion"])
    assert min(shift, 1 - shift) < 0.05  # within a step of the 21-step grid
    for name in mk.FIT_JOINTS:
        np.testing.assert_allclose(fitted[name], mk._shifted(want[name], shift), atol=1.0, err_msg=name)
    # the fitted coefficients, driven through the walker, reproduce the target on the ankle's phase
    from vision_motion.walker import _gait

    table = _gait._COEFFICIENTS["run_real"]
    try:
        table.update({name: tuple(fitted[name]) for name in mk.FIT_JOINTS})
        got = mk.fourier_fit(W.simulate_walker("run", cycles=4.0, fps=60.0, params=W.sample_params("run", run_blend=1.0)).joints3d, 60.0)
    finally:
        table.update(shipped)
    for name in mk.FIT_JOINTS:  # (the anchors differ by 5-40 deg in these coefficients)
        np.testing.assert_allclose(got[name], target[name], atol=1.0, err_msg=name)


@pytest.mark.skipif(not (SHARED / "mocap" / "cmu-amc" / "09").is_dir(), reason="needs ../shared/mocap/cmu-amc")
def test_the_shipped_run_real_anchor_is_the_fit_to_cmu09(mk):
    real = [mk.fourier_fit(*mk.real_clip(p, 30.0, 4.0)) for p in sorted((SHARED / "mocap" / "cmu-amc" / "09").glob("*.amc"))]
    target = {name: np.mean([r[name] for r in real], axis=0) for name in mk.FIT_JOINTS}
    fitted = mk.fit_walker(target, 60.0)
    for name in mk.FIT_JOINTS:
        np.testing.assert_allclose(W.COEFFICIENTS["run_real"][name], fitted[name], atol=0.06, err_msg=name)


def test_main_without_the_data_exits_2(mk, tmp_path, capsys):
    assert mk.main(["--shared", str(tmp_path)]) == 2
    assert "cmu-amc" in capsys.readouterr().err
