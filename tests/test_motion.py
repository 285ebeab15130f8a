"""Tests of vision_motion.motion: ASF/AMC, C3D and table readers, read_motion, the BVH additions (depth, Frame Time,
CMU-MB layout, T-pose), on small files the tests write and on the real recordings of ../shared (skipped when absent).

Real data read here (never copied into the package or fixtures):

- CMU Graphics Lab Motion Capture Database, subjects 07 and 09 (ASF/AMC): "The data used in this project was obtained
  from mocap.cs.cmu.edu. The database was created with funding from NSF EIA-0196217."
- biomechZoo sample study (C3D, Apache-2.0): P. C. Dixon, J. J. Loh, Y. Michaud-Paquette, D. J. Pearsall, "biomechZoo:
  An open-source toolbox for the processing, analysis, and visualization of biomechanical movement data", Computer
  Methods and Programs in Biomedicine 140 (2017).
- University of Calgary Normal & Abnormal Gait Dataset (Kinect v2, research use only): P. Kozlow, N. Abid and
  S. Yanushkevich, "Utilizing gait traits to improve e-border watchlist performance", IEEE SSCI 2017, pp. 1-8.
- Bandai-Namco Research Motion Dataset, CC BY-NC 4.0: Kobayashi et al., arXiv:2306.08861 (2023).
"""
from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from conftest import SHARED_MOCAP
from vision_motion import motion as M
from vision_motion.errors import InputError
from vision_motion.markers import HIP, MARKER_INDEX, MARKER_NAMES, N_MARKERS

SHARED_GAIT = SHARED_MOCAP.parent / "gait"
CMU_AMC = SHARED_MOCAP / "cmu-amc"
needs_amc = pytest.mark.skipif(not CMU_AMC.is_dir(), reason=f"CMU ASF/AMC files not found at {CMU_AMC}")
needs_c3d = pytest.mark.skipif(not (SHARED_GAIT / "biomechzoo").is_dir(), reason=f"biomechZoo C3D files not found at {SHARED_GAIT}")
needs_kinect = pytest.mark.skipif(not (SHARED_GAIT / "ucalgary").is_dir(), reason=f"UCalgary Kinect tables not found at {SHARED_GAIT}")
needs_bvh = pytest.mark.skipif(not (SHARED_MOCAP / "walk").is_dir(), reason=f"BVH clips not found at {SHARED_MOCAP}")
I = MARKER_INDEX


def _left_side(m: M.Motion3D, a: str = "left_shoulder", b: str = "right_shoulder") -> float:
    """Median of (left - right point) along the performer's left of the mean travel direction (yaw + 90 deg)."""
    yaw = np.radians(M.estimate_heading(m).mean_travel_deg())
    left = np.array([-np.sin(yaw), 0.0, -np.cos(yaw)])
    return float(np.median((m.joints3d[:, I[a]] - m.joints3d[:, I[b]]) @ left))


def _check_body(m: M.Motion3D, hip_head: tuple[float, float]) -> dict[str, float]:
    """Shape, finite values, hip-head distance in range, ankles below knees below hip below head (median heights)."""
    assert m.joints3d.shape == (m.n_frames, N_MARKERS, 3) and np.isfinite(m.joints3d).all()
    y = np.median(m.joints3d[..., 1], axis=0)
    assert y[I["left_ankle"]] < y[I["left_knee"]] < y[HIP] < y[I["left_shoulder"]] < y[I["head"]]
    assert y[I["right_ankle"]] < y[I["right_knee"]] < y[HIP] < y[I["right_shoulder"]]
    s = M.motion_summary(m)
    assert hip_head[0] <= s["hip_head_m"] <= hip_head[1]
    return s


# --------------------------------------------------------------------------- BVH additions


def _chain_bvh(depth: int, frame_time: str = "0.04") -> str:
    lines = ["HIERARCHY", "ROOT J0", "{", "OFFSET 0 0 0", "CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation"]
    for k in range(1, depth):
        lines += [f"JOINT J{k}", "{", "OFFSET 0 1 0", "CHANNELS 3 Zrotation Xrotation Yrotation"]
    lines += ["End Site", "{", "OFFSET 0 1 0", "}"] + ["}"] * depth
    zeros = " ".join(["0"] * (6 + 3 * (depth - 1)))
    return "\n".join(lines + ["MOTION", "Frames: 1", f"Frame Time: {frame_time}", zeros]) + "\n"


def test_deep_nesting_is_refused_cleanly_and_deep_chains_parse():
    data = M.parse_bvh(_chain_bvh(200))  # deeper than the old recursive parser's comfort, within the limit
    assert len(data.joints) == 200 and data.joints[-1].parent == 198
    np.testing.assert_allclose(M.forward_kinematics(data)[0, -1], [0, 199, 0])
    with pytest.raises(InputError, match=rf"^deep\.bvh: expected joints nested at most {M.MAX_NESTING} deep, got deeper nesting at joint 'J{M.MAX_NESTING}'"):
        M.parse_bvh(_chain_bvh(1500), source="deep.bvh")


@pytest.mark.parametrize("ft", ["1e-320", "1e300", "0.00001", "11"])
def test_frame_time_out_of_range_is_refused(ft):
    with pytest.raises(InputError, match=rf"^x\.bvh: expected a 'Frame Time:' of 0\.0001 to 10 seconds per frame \(0\.1 to 10000 fps\), got {ft} seconds"):
        M.parse_bvh(_chain_bvh(2, ft), source="x.bvh")
    assert M.parse_bvh(_chain_bvh(2, "0.0083333")).fps == 120.0


def _mb_bvh(*, unit: float, tpose: bool, cmu: bool) -> tuple[str, np.ndarray]:
    """A CMU-MB (MotionBuilder naming) skeleton: shin 0.42 m in ``unit`` metres per file unit, hip moving +x."""
    u = 1.0 / unit
    hip_kids = ("LHipJoint", "RHipJoint") if cmu else ()
    legs = []
    for side, sx in (("Left", -1), ("Right", 1)):
        chain = [(f"{side}UpLeg", (0, 0, 0.1 * sx)), (f"{side}Leg", (0, -0.45, 0)), (f"{side}Foot", (0, -0.42, 0))]
        legs.append(chain)
    arms = []
    for side, sx in (("Left", -1), ("Right", 1)):
        arms.append([(f"{side}Shoulder", (0, 0.45, 0.05 * sx)), (f"{side}Arm", (0, 0, 0.15 * sx)), (f"{side}ForeArm", (0, -0.28, 0)), (f"{side}Hand", (0, -0.25, 0))])
    spine = [("Spine", (0, 0.1, 0)), ("Neck", (0, 0.4, 0)), ("Head", (0, 0.1, 0))]
    rot = "CHANNELS 3 Zrotation Yrotation Xrotation"
    names = ["Hips"]

    def block(chain, extra=None):
        out, close = [], 0
        for nm, off in chain:
            names.append(nm)
            out += [f"JOINT {nm}", "{", "OFFSET " + " ".join(f"{v * u:.9g}" for v in off), rot]
            close += 1
            if extra is not None and nm == "Spine":
                for e in extra:
                    out += e
        return out + ["End Site", "{", "OFFSET 0 1 0", "}"] + ["}"] * close

    lines = ["HIERARCHY", "ROOT Hips", "{", "OFFSET 0 0 0", "CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation"]
    for k in hip_kids:
        names.append(k)
        lines += [f"JOINT {k}", "{", "OFFSET 0 0 0", rot, "End Site", "{", "OFFSET 0 1 0", "}", "}"]
    for leg in legs:
        lines += block(leg)
    lines += block(spine, extra=[block(a) for a in arms])
    lines.append("}")
    n_rot = len(names) - 1
    frames = []
    for f in range(4):
        vals = [0.1 * f * u, 0.95 * u, 0.0, 0.0, 0.0, 0.0] + [0.0] * (3 * n_rot)
        vals[6 + 3 * names[1:].index("LeftArm")] = 0.0 if (tpose and f == 0) else 20.0  # arms down in the motion
        frames.append(" ".join(f"{v:.9g}" for v in vals))
    if tpose:
        frames[0] = " ".join(["0"] * 6 + ["0"] * (3 * n_rot))
    text = "\n".join(lines + ["MOTION", "Frames: 4", "Frame Time: 0.0083333", *frames]) + "\n"
    hip = np.array([[0.1 * f, 0.95, 0.0] for f in range(4)])
    return text, hip


@pytest.mark.parametrize("unit, units", [(M.CMU_UNIT_M, "CMU units"), (0.01, "cm"), (0.0254, "inch")])
def test_cmu_mb_layout_detected_unit_inferred(tmp_path, unit, units):
    text, hip = _mb_bvh(unit=unit, tpose=False, cmu=True)
    p = tmp_path / "mb.bvh"
    p.write_text(text)
    m = M.read_bvh(p)
    assert m.skeleton == M.CMU_MB and m.units.startswith(units) and m.scale == pytest.approx(unit)
    assert m.joint_names[I["left_shoulder"]] == "LeftArm" and m.joint_names[I["left_knee"]] == "LeftLeg"
    np.testing.assert_allclose(m.joints3d[:, HIP], hip, atol=1e-6)
    np.testing.assert_allclose(np.linalg.norm(m.joints3d[:, I["left_knee"]] - m.joints3d[:, I["left_ankle"]], axis=1), 0.42, atol=1e-6)
    assert "NSF EIA-0196217" in m.meta["credit"] and "dropped_first_frame" not in m.meta and m.n_frames == 4


def test_cmu_mb_tpose_dropped_and_credit_only_for_cmu_files(tmp_path):
    text, hip = _mb_bvh(unit=0.01, tpose=True, cmu=False)
    p = tmp_path / "mb.bvh"
    p.write_text(text)
    m = M.read_bvh(p)
    assert m.n_frames == 3 and m.meta["dropped_first_frame"] == "rest pose (T-pose)"
    np.testing.assert_allclose(m.joints3d[:, HIP], hip[1:], atol=1e-9)
    assert "credit" not in m.meta  # the MotionBuilder naming without CMU's hip joints: not a CMU file
    kept = M.read_bvh(p, drop_tpose=False)
    assert kept.n_frames == 4 and "dropped_first_frame" not in kept.meta
    with pytest.raises(InputError, match=r"scale: expected metres per file unit or 'auto', got 'cm'"):
        M.read_bvh(p, scale="cm")


@needs_bvh
@pytest.mark.mocap
def test_read_motion_on_a_bvh_is_read_bvh_plus_its_format():
    path = SHARED_MOCAP / "walk" / "dataset-2_walk_normal_001.bvh"
    a, b = M.read_motion(path), M.read_bvh(path)
    np.testing.assert_array_equal(a.joints3d, b.joints3d)
    assert a.meta == {**b.meta, "format": "bvh"} and a.skeleton == M.BN and a.fps == 30.0
    _check_body(a, (0.4, 0.7))
    assert _left_side(a) > 0.2


# --------------------------------------------------------------------------- ASF/AMC (synthetic)

BONES = [  # name, parent, direction, length, axis, dof
    ("lhipjoint", "root", (1, 0, 0), 1, "0 0 0", ""), ("lfemur", "lhipjoint", (0, -1, 0), 4, "0 0 0", "rx ry rz"),
    ("ltibia", "lfemur", (0, -1, 0), 4, "0 0 0", "rx"), ("lfoot", "ltibia", (0, 0, 1), 1, "0 0 0", "rx rz"),
    ("rhipjoint", "root", (-1, 0, 0), 1, "0 0 0", ""), ("rfemur", "rhipjoint", (0, -1, 0), 4, "0 0 0", "rx ry rz"),
    ("rtibia", "rfemur", (0, -1, 0), 4, "0 0 90", "rx"), ("rfoot", "rtibia", (0, 0, 1), 1, "0 0 0", "rx rz"),
    ("lowerback", "root", (0, 1, 0), 2, "0 0 0", "rx ry rz"), ("upperneck", "lowerback", (0, 1, 0), 1, "0 0 0", ""),
    ("head", "upperneck", (0, 1, 0), 1, "0 0 0", "rx"),
    ("lclavicle", "lowerback", (1, 0, 0), 1, "0 0 0", ""), ("lhumerus", "lclavicle", (0, -1, 0), 2, "0 0 0", "rx"),
    ("lradius", "lhumerus", (0, -1, 0), 2, "0 0 0", "rx"), ("lwrist", "lradius", (0, -1, 0), 0.5, "0 0 0", ""),
    ("rclavicle", "lowerback", (-1, 0, 0), 1, "0 0 0", ""), ("rhumerus", "rclavicle", (0, -1, 0), 2, "0 0 0", "rx"),
    ("rradius", "rhumerus", (0, -1, 0), 2, "0 0 0", "rx"), ("rwrist", "rradius", (0, -1, 0), 0.5, "0 0 0", ""),
]


def _asf(length_unit: str = "1.0", angle: str = "deg", drop: str | None = None) -> str:
    lines = [":version 1.10", ":name test", ":units", "  mass 1.0", f"  length {length_unit}", f"  angle {angle}",
             ":root", "  order TX TY TZ RX RY RZ", "  axis XYZ", "  position 0 0 0", "  orientation 0 0 0", ":bonedata"]
    for k, (name, _, d, length, axis, dof) in enumerate(BONES, start=1):
        if name == drop:
            continue
        lines += ["  begin", f"    id {k}", f"    name {name}", "    direction " + " ".join(map(str, d)), f"    length {length}", f"    axis {axis} XYZ"]
        lines += [f"    dof {dof}"] if dof else []
        lines.append("  end")
    lines += [":hierarchy", "  begin"]
    kids: dict[str, list[str]] = {}
    for name, parent, *_ in BONES:
        kids.setdefault(parent, []).append(name)
    lines += [f"    {p} {' '.join(c)}" for p, c in kids.items()] + ["  end"]
    return "\n".join(lines) + "\n"


def _amc(frames: list[dict[str, list[float]]], unit_line: str = ":DEGREES") -> str:
    lines = ["# test", ":FULLY-SPECIFIED", unit_line]
    for f, vals in enumerate(frames, start=1):
        lines.append(str(f))
        for name, *_, dof in [("root", None, None, None, None, "tx ty tz rx ry rz"), *BONES]:
            if dof:
                v = vals.get(name, [0.0] * len(dof.split()))
                lines.append(name + " " + " ".join(f"{x:.12g}" for x in v))
    return "\n".join(lines) + "\n"


FRAMES = [
    {"root": [0, 10, 0, 0, 0, 0]},
    {"root": [0, 10, 0, 0, 0, 0], "lfemur": [90, 0, 0], "rtibia": [90]},
    {"root": [0, 10, 0, 0, 90, 0]},
    {"root": [1, 2, 3, 30, -40, 50]},
]


def _write_amc(tmp_path, frames=FRAMES, asf=None, name="01_02.amc", unit_line=":DEGREES"):
    (tmp_path / "01.asf").write_text(asf or _asf())
    p = tmp_path / name
    p.write_text(_amc(frames, unit_line))
    return p


def test_asf_amc_hand_computed_positions(tmp_path):
    m = M.read_amc(_write_amc(tmp_path), scale=1.0)
    assert m.skeleton == M.CMU_ASF and m.fps == 120.0 and m.n_frames == 4 and "NSF EIA-0196217" in m.meta["credit"]
    assert m.joint_names[I["head"]] == "head" and m.joint_names[HIP] == "root"
    rest = {"hip": (0, 10, 0), "head": (0, 13, 0), "left_shoulder": (1, 12, 0), "left_elbow": (1, 10, 0), "left_wrist": (1, 8, 0),
            "right_shoulder": (-1, 12, 0), "left_knee": (1, 6, 0), "left_ankle": (1, 2, 0), "right_knee": (-1, 6, 0), "right_ankle": (-1, 2, 0)}
    for k, v in rest.items():
        np.testing.assert_allclose(m.joints3d[0, I[k]], v, atol=1e-12)
    # frame 2: lfemur rx=90 swings the left shin forward to -z; rtibia's frame is Rz(90), so its rx turns about world y (no change)
    np.testing.assert_allclose(m.joints3d[1, I["left_knee"]], (1, 10, -4), atol=1e-12)
    np.testing.assert_allclose(m.joints3d[1, I["left_ankle"]], (1, 10, -8), atol=1e-12)
    np.testing.assert_allclose(m.joints3d[1, I["right_ankle"]], (-1, 2, 0), atol=1e-12)
    # frame 3: root RY=90 maps (x, y, z) -> (z, y, -x) about the root
    np.testing.assert_allclose(m.joints3d[2, I["left_knee"]], (0, 6, -1), atol=1e-12)
    # frame 4: root rotations applied in the order RX, RY, RZ = scipy's extrinsic "xyz"
    r = Rotation.from_euler("xyz", [30, -40, 50], degrees=True)
    for k, v in rest.items():
        np.testing.assert_allclose(m.joints3d[3, I[k]], np.array([1, 2, 3]) + r.apply(np.array(v) - [0, 10, 0]), atol=1e-12)


def test_asf_units_radians_fps_and_head_offset(tmp_path):
    frames = [{"root": [0, 10, 0, 0, np.pi / 2, 0]}]
    p = _write_amc(tmp_path, asf=_asf(length_unit="0.45", angle="rad"), frames=frames, unit_line="")
    m = M.read_amc(p, fps=60)
    assert m.scale == pytest.approx(0.0254 / 0.45) and m.units == "1/0.45 inch" and m.fps == 60.0
    np.testing.assert_allclose(m.joints3d[0, I["left_knee"]], np.array([0, 6, -1]) * m.scale, atol=1e-12)
    up = M.read_amc(p, fps=60, head_offset_m=0.1)
    np.testing.assert_allclose(up.joints3d[0, I["head"]] - m.joints3d[0, I["head"]], [0, 0.1, 0], atol=1e-12)
    (tmp_path / "deg").mkdir()
    p2 = _write_amc(tmp_path / "deg", frames=frames, unit_line=":RADIANS")  # the AMC's own unit line wins over the ASF's
    np.testing.assert_allclose(M.read_amc(p2, scale=1.0).joints3d[0, I["left_knee"]], [0, 6, -1], atol=1e-9)  # pi/2 written with 12 digits


def test_amc_cut_off_last_frame_dropped_missing_bone_mid_file_refused(tmp_path):
    text = _amc(FRAMES)
    p = tmp_path / "01_03.amc"
    (tmp_path / "01.asf").write_text(_asf())
    p.write_text(text.rsplit("\n", 3)[0] + "\n")  # the last two bone lines of frame 4 lost
    assert M.read_amc(p).n_frames == 3
    lines = text.splitlines()
    p.write_text("\n".join(ln for k, ln in enumerate(lines) if not (ln.startswith("ltibia") and k < len(lines) // 2)) + "\n")
    with pytest.raises(InputError, match=r"01_03\.amc: expected every bone of the skeleton in each frame \(13 lines\), got frame 1 without ltibia\. The file is truncated"):
        M.read_amc(p)


@pytest.mark.parametrize(
    "edit, pattern",
    [
        (lambda t: t.replace("ltibia 0", "ltibia 0 0", 1), r"expected 1 values for bone 'ltibia', got 2 on line"),
        (lambda t: t.replace("ltibia 0", "lshin 0", 1), r"expected bones of the ASF skeleton, got unknown bone 'lshin'"),
        (lambda t: t.replace("ltibia 0", "ltibia nan", 1), r"expected finite numbers in the AMC file, got NaN or infinite values for bone 'ltibia'"),
        (lambda t: t.replace("ltibia 0", "ltibia x", 1), r"expected numbers in the AMC file, got 'ltibia x'"),
        (lambda t: t.replace("\n2\n", "\n3\n", 1), r"expected frame 2 next, got frame 3"),
        (lambda t: "root 1 2 3\n" + t, r"expected an AMC file: a frame number before the bone lines"),
        (lambda t: "# nothing\n", r"expected at least one frame of motion, got no frames"),
    ],
)
def test_bad_amc(tmp_path, edit, pattern):
    p = _write_amc(tmp_path)
    p.write_text(edit(p.read_text()))
    with pytest.raises(InputError, match=r"01_02\.amc: " + pattern):
        M.read_amc(p)


def test_bad_asf_and_missing_skeleton_file(tmp_path):
    p = _write_amc(tmp_path)
    (tmp_path / "01.asf").write_text("HIERARCHY\nROOT Hips\n")
    with pytest.raises(InputError, match=r"01\.asf: expected an ASF file with :root, :bonedata and :hierarchy sections"):
        M.read_amc(p)
    (tmp_path / "01.asf").write_text(_asf(drop="ltibia"))
    with pytest.raises(InputError, match=r"01\.asf: expected a :hierarchy naming the bones of :bonedata, got unknown bone 'ltibia'"):
        M.read_amc(p)
    (tmp_path / "01.asf").write_text(_asf().replace("name lwrist", "name lpalm").replace("lradius lwrist", "lradius lpalm"))
    with pytest.raises(InputError, match=r"01\.asf skeleton: expected the joints of a known layout \(CMU-ASF\), got a file of which CMU-ASF lacks lwrist"):
        M.read_amc(p)
    (tmp_path / "01.asf").unlink()
    with pytest.raises(InputError, match=r"asf: expected the skeleton file of 01_02\.amc beside it \(01\.asf or a single \.asf\), got no \.asf file"):
        M.read_amc(p)
    (tmp_path / "a.asf").write_text(_asf())
    (tmp_path / "b.asf").write_text(_asf())
    with pytest.raises(InputError, match=r"got 2 \.asf files \(a\.asf, b\.asf\)"):
        M.read_amc(p)
    assert M.read_amc(p, asf=tmp_path / "a.asf").n_frames == 4


# --------------------------------------------------------------------------- C3D (synthetic, written with ezc3d)

PIG_LABELS = ["LFHD", "RFHD", "LBHD", "RBHD", "LSHO", "RSHO", "LELB", "RELB", "LWRA", "LWRB", "RWRA", "RWRB",
              "LASI", "RASI", "SACR", "LKNE", "RKNE", "LANK", "RANK", "C7"]


def _pig_body() -> dict[str, np.ndarray]:
    """Lab frame (Z up, mm), walking +Y: the performer's left is -X."""
    pos = {"LFHD": (-60, 80, 1700), "RFHD": (60, 80, 1700), "LBHD": (-60, -80, 1700), "RBHD": (60, -80, 1700),
           "LSHO": (-180, 0, 1450), "RSHO": (180, 0, 1450), "LELB": (-200, 0, 1150), "RELB": (200, 0, 1150),
           "LWRA": (-210, 20, 900), "LWRB": (-190, -20, 900), "RWRA": (210, 20, 900), "RWRB": (190, -20, 900),
           "LASI": (-120, 60, 1000), "RASI": (120, 60, 1000), "SACR": (0, -100, 1000), "LKNE": (-100, 0, 500),
           "RKNE": (100, 0, 500), "LANK": (-90, 0, 80), "RANK": (90, 0, 80), "C7": (0, -50, 1500)}
    return {k: np.array(v, float) for k, v in pos.items()}


def _write_c3d(path, *, labels=PIG_LABELS, n=120, gaps=(), events=(), units="mm"):
    ezc3d = pytest.importorskip("ezc3d")
    body = _pig_body()
    c = ezc3d.c3d()
    c["parameters"]["POINT"]["RATE"]["value"] = [100.0]
    c["parameters"]["POINT"]["LABELS"]["value"] = list(labels)
    c["parameters"]["POINT"]["UNITS"]["value"] = [units]
    pts = np.ones((4, len(labels), n))
    for i, lab in enumerate(labels):
        pts[:3, i] = (body[lab][:, None] + np.outer([0, 12.0, 0], np.arange(n)))  # 1.2 m/s along +Y
    for lab, a, b in gaps:
        pts[:3, labels.index(lab), a:b] = np.nan
    c["data"]["points"] = pts
    for t, context, label in events:
        c.add_event(time=[0, t], context=context, label=label)
    c.write(str(path))
    return path


def test_c3d_points_units_axes_and_events(tmp_path):
    p = _write_c3d(tmp_path / "walk.c3d", gaps=[("LBHD", 5, 9)], events=[(0.3, "Left", "Foot Strike"), (0.1, "Right", "Foot Off")])
    m = M.read_c3d(p)
    assert m.skeleton == M.PIG and m.fps == 100.0 and m.n_frames == 120 and m.units == "mm" and m.scale == 0.001
    body = _pig_body()
    lab = lambda k: np.array([body[k][0], body[k][2], -body[k][1]]) / 1000  # noqa: E731  Z-up lab -> y up
    np.testing.assert_allclose(m.joints3d[0, I["head"]], np.mean([lab(k) for k in ("LFHD", "RFHD", "LBHD", "RBHD")], axis=0), atol=1e-9)
    np.testing.assert_allclose(m.joints3d[0, HIP], 0.25 * lab("LASI") + 0.25 * lab("RASI") + 0.5 * lab("SACR"), atol=1e-9)
    np.testing.assert_allclose(m.joints3d[0, I["left_wrist"]], (lab("LWRA") + lab("LWRB")) / 2, atol=1e-9)
    np.testing.assert_allclose(m.joints3d[:, I["head"]], m.joints3d[:, I["head"]][0] + np.outer(np.arange(120), [0, 0, -0.012]), atol=1e-9)  # gap filled
    assert m.meta["gaps_filled"] == {"LBHD": 4} and m.joint_names[HIP] == "LASI+RASI+SACR"
    assert [(e["label"], e["context"], e["frame"]) for e in m.meta["events"]] == [("Foot Off", "Right", 10), ("Foot Strike", "Left", 30)]
    assert M.gait_events(m, "foot strike", "left")[0]["time_s"] == pytest.approx(0.3)
    assert M.estimate_heading(m).mean_travel_deg() == pytest.approx(90.0)  # lab +Y -> project -z = yaw +90
    assert _left_side(m) == pytest.approx(0.36)
    mm = M.read_c3d(p, skeleton={k: v for k, v in zip(MARKER_NAMES, ["C7", "LSHO", "RSHO", "LELB", "RELB", ["LWRA"], "RWRA", ["LASI", "RASI"], "LKNE", "RKNE", "LANK", "RANK"])})
    np.testing.assert_allclose(mm.joints3d[0, HIP], (lab("LASI") + lab("RASI")) / 2, atol=1e-9)
    assert mm.skeleton == "custom" and mm.meta["events"] == m.meta["events"]


def test_c3d_errors(tmp_path):
    p = _write_c3d(tmp_path / "a.c3d", labels=[k for k in PIG_LABELS if k != "RSHO"])
    with pytest.raises(InputError, match=r"a\.c3d skeleton: expected the markers of point 'right_shoulder' \(RSHO\) of the PiG recipe, got a file without RSHO"):
        M.read_c3d(p)
    p = _write_c3d(tmp_path / "b.c3d", gaps=[("LKNE", 10, 40)])
    with pytest.raises(InputError, match=r"b\.c3d: expected marker 'LKNE' with gaps of at most 0\.25 s \(25 frames\), got a gap of 30 frames"):
        M.read_c3d(p)
    assert M.read_c3d(p, max_gap_s=0.5).meta["gaps_filled"] == {"LKNE": 30}
    p = _write_c3d(tmp_path / "c.c3d", units="furlong")
    with pytest.raises(InputError, match=r"c\.c3d: expected POINT:UNITS of mm, .*got 'furlong'"):
        M.read_c3d(p)
    good = _write_c3d(tmp_path / "d.c3d").read_bytes()
    (tmp_path / "t.c3d").write_bytes(good[: len(good) // 2])  # ezc3d crashes the interpreter on some such files
    with pytest.raises(InputError, match=r"t\.c3d: expected a complete C3D file of at least \d+ bytes \(120 frames of 20 points, as its header says\), got \d+ bytes\. The file is truncated"):
        M.read_c3d(tmp_path / "t.c3d")
    (tmp_path / "r.c3d").write_bytes(np.random.default_rng(0).integers(0, 256, 3000, dtype=np.uint8).tobytes())
    with pytest.raises(InputError, match=r"r\.c3d: expected a C3D file"):
        M.read_c3d(tmp_path / "r.c3d")


# --------------------------------------------------------------------------- tables (synthetic)


def _kinect_rows(n=5, nan_at=None, extra=True):
    head = [f"{j} X, Y, Z" for j in M.KINECT_V2_JOINTS]
    header = ",".join(head).split(",") + (["SholdD", "LSHD", " HipDX "] if extra else [])
    rows = []
    for f in range(n):
        row = []
        for k, _ in enumerate(M.KINECT_V2_JOINTS):
            row += [0.01 * k, 0.1 * k, 4.0 - 0.04 * f]
        rows.append([f"{v:g}" for v in row] + (["0.3", "0.5", "0.1"] if extra else []))
    if nan_at is not None:
        rows[nan_at[0]][nan_at[1]] = ""
    return header, rows


def _csv(path, header, rows, delim=","):
    path.write_text("\n".join(delim.join(r) for r in [header, *rows]) + "\n")
    return path


def test_kinect_v2_preset_detected_extra_columns_ignored(tmp_path):
    header, rows = _kinect_rows()
    m = M.read_table(_csv(tmp_path / "k.csv", header, rows))
    assert m.skeleton == M.KINECT_V2 and m.fps == 30.0 and m.meta["fps_from"] == "kinect_v2 default" and m.n_frames == 5
    k = M.KINECT_V2_JOINTS.index("Spine Base")
    np.testing.assert_allclose(m.joints3d[:, HIP], [[0.01 * k, 0.1 * k, 4.0 - 0.04 * f] for f in range(5)])
    assert m.joint_names[I["left_knee"]] == "Knee Left" and M.read_table(tmp_path / "k.csv", fps=15).fps == 15.0
    assert set(M.header_triples(header)) == {j.replace(" ", "").lower() for j in M.KINECT_V2_JOINTS}


def test_marker_named_csv_and_npz_tables(tmp_path, rng):
    pts = rng.normal(size=(6, N_MARKERS, 3))
    header = [f"{m}_{a}" for m in MARKER_NAMES for a in "xyz"]
    rows = [[repr(float(v)) for v in fr.ravel()] for fr in pts]
    p = _csv(tmp_path / "m.tsv", header, rows, delim="\t")
    with pytest.raises(InputError, match=r"fps: expected the frame rate of the table, got None\. The table does not store it"):
        M.read_table(p)
    m = M.read_table(p, fps=50, scale=0.001)
    assert m.skeleton == "markers" and m.fps == 50.0
    np.testing.assert_allclose(m.joints3d, pts * 0.001, atol=1e-15)
    names = [f"J{k}" for k in range(N_MARKERS)]
    np.savez(tmp_path / "a.npz", joints=pts, joint_names=np.array(names), fps=np.float64(25))
    np.savez(tmp_path / "b.npz", **{n: pts[:, k] for k, n in enumerate(names)})
    mapping = dict(zip(MARKER_NAMES, names))
    for f in ("a.npz", "b.npz"):
        t = M.read_table(tmp_path / f, skeleton=mapping, fps=None if f == "a.npz" else 25)
        np.testing.assert_array_equal(t.joints3d, pts)
        assert t.fps == 25.0 and t.skeleton == "custom"


@pytest.mark.parametrize(
    "case, pattern",
    [
        ("short_row", r"expected 57 values per row \(as the header has columns\), got 56 values on line 3"),
        ("no_triples", r"expected a header with joint column triples"),
        ("missing_joint", r"skeleton: expected the joints of a known table layout \(markers, kinect_v2\), got joints"),
        ("nan", r"expected joint 'Knee Left' without gaps longer than 0 s, got 1 frames of empty or NaN values"),
        ("text", r"expected numbers in the table, got 'abc' on line 2, column 4"),
        ("header_only", r"expected a header row and at least one row of values, got 1 rows"),
    ],
)
def test_bad_tables(tmp_path, case, pattern):
    header, rows = _kinect_rows(nan_at=(1, 3 * M.KINECT_V2_JOINTS.index("Knee Left")) if case == "nan" else None)
    if case == "short_row":
        rows[1] = rows[1][:-1]
    elif case == "no_triples":
        header = [f"c{k}" for k in range(len(header))]
    elif case == "missing_joint":
        header = [h.replace("Knee Left", "Knee L") for h in header]
    elif case == "text":
        rows[0][3] = "abc"
    elif case == "header_only":
        rows = []
    p = _csv(tmp_path / "t.csv", header, rows)
    with pytest.raises(InputError, match=pattern):
        M.read_table(p)
    if case == "nan":
        assert np.isfinite(M.read_table(p, max_gap_s=0.1).joints3d).all()


# --------------------------------------------------------------------------- read_motion


def test_read_motion_detects_every_format(tmp_path):
    amc = _write_amc(tmp_path)
    c3d = _write_c3d(tmp_path / "w.c3d")
    header, rows = _kinect_rows()
    csv = _csv(tmp_path / "k.csv", header, rows)
    text, _ = _mb_bvh(unit=0.01, tpose=False, cmu=True)
    (tmp_path / "b.bvh").write_text(text)
    expect = {amc: ("amc", M.CMU_ASF), c3d: ("c3d", M.PIG), csv: ("table", M.KINECT_V2), tmp_path / "b.bvh": ("bvh", M.CMU_MB)}
    for path, (fmt, sk) in expect.items():
        m = M.read_motion(path)
        assert (M.detect_format(path), m.meta["format"], m.skeleton) == (fmt, fmt, sk)
        s = M.motion_summary(m)
        assert s["frames"] == m.n_frames and s["skeleton"] == sk
        odd = tmp_path / f"renamed_{fmt}.dat"
        odd.write_bytes(path.read_bytes())
        if fmt != "amc":  # an AMC needs its ASF's name beside it
            assert M.detect_format(odd) == fmt
    saved = M.save_motion3d(tmp_path / "s.npz", M.read_motion(c3d))
    back = M.read_motion(saved)
    assert back.meta["format"] == "motion3d" and back.meta["events"] == [] and back.skeleton == M.PIG
    assert M.read_motion(saved, fps=50).fps == 50.0 and M.read_motion(saved, fps=50).meta["fps_in_file"] == 100.0
    assert M.read_motion(amc, fps=30, scale=1.0).fps == 30.0
    with pytest.raises(InputError, match=r"path: expected a motion file \(the \.amc of this ASF skeleton\), got .*01\.asf\. Pass the \.amc"):
        M.read_motion(tmp_path / "01.asf")
    with pytest.raises(InputError, match=r"format: expected one of"):
        M.read_motion(csv, format="fbx")
    with pytest.raises(InputError, match=r"expected a header with joint column triples"):
        M.read_motion(tmp_path / "b.bvh", format="table")


# --------------------------------------------------------------------------- real recordings (../shared)


def _amc_frame_count(path) -> int:
    return sum(1 for ln in path.read_text().splitlines() if ln.strip().isdigit())


@needs_amc
@pytest.mark.mocap
@pytest.mark.parametrize("rel", ["07/07_01.amc", "07/07_05.amc", "07/07_12.amc", "09/09_06.amc"])
def test_real_cmu_amc(rel):
    path = CMU_AMC / rel
    m = M.read_motion(path)
    cut_off = rel == "07/07_12.amc"  # the copy ends in the middle of its last frame
    assert m.n_frames == _amc_frame_count(path) - cut_off and m.fps == 120.0 and m.skeleton == M.CMU_ASF
    assert m.units == "1/0.45 inch" and "NSF EIA-0196217" in m.meta["credit"]
    s = _check_body(m, (0.5, 0.6))  # the start of the head bone (base of the skull)
    shin = np.linalg.norm(m.joints3d[:, I["left_knee"]] - m.joints3d[:, I["left_ankle"]], axis=1)
    np.testing.assert_allclose(shin, shin[0], rtol=1e-9)  # rigid bones
    assert 0.38 < shin[0] < 0.46
    assert _left_side(m) > 0.3 and _left_side(m, "left_knee", "right_knee") > 0.1
    assert abs(s["travel_vs_facing_deg"]) < 10 and abs(s["heading_change_deg"]) < 15
    run = rel.startswith("09")
    assert (3.0 if run else 0.8) < s["speed_mps"] < (4.5 if run else 2.2)
    assert (140 if run else 70) < s["cadence_steps_per_min"] < (190 if run else 150)


C3D_STRAIGHT = ["HC002D_Straight_HC002D06.c3d", "HC021A_Straight_HC21A06.c3d", "HC036A_Straight_HC036A10.c3d",
                "HC042A_Straight_HC042A13.c3d", "HC031A_Straight_HC031A06.c3d"]


@needs_c3d
@pytest.mark.mocap
@pytest.mark.parametrize("name", C3D_STRAIGHT)
def test_real_biomechzoo_c3d(name):
    m = M.read_motion(SHARED_GAIT / "biomechzoo" / name)
    assert m.meta["format"] == "c3d" and m.skeleton == M.PIG and m.fps == 100.0
    assert 110 <= m.n_frames <= 320
    _check_body(m, (0.44, 0.75))  # the head centre (mean of the head markers), subjects 1.23-1.79 m tall
    assert abs(M.estimate_heading(m).mean_travel_deg() - 90) < 10 or abs(M.estimate_heading(m).mean_travel_deg() + 90) < 10
    assert _left_side(m) > 0.2 and _left_side(m, "left_knee", "right_knee") > 0.1
    fwd_yaw = np.radians(M.estimate_heading(m).mean_travel_deg())
    fwd = np.array([np.cos(fwd_yaw), 0, -np.sin(fwd_yaw)])
    events = M.gait_events(m)
    assert len(events) == {"HC036A_Straight_HC036A10.c3d": 9, "HC031A_Straight_HC031A06.c3d": 0}.get(name, 4)
    for e in events:  # at a foot strike that foot leads, at a foot off it trails
        lead = (m.joints3d[e["frame"], I["left_ankle"]] - m.joints3d[e["frame"], I["right_ankle"]]) @ fwd
        sign = (1 if e["context"] == "Left" else -1) * (1 if e["label"] == "Foot Strike" else -1)
        assert sign * lead > 0.3, e
    if name.startswith("HC002D"):
        assert m.meta["gaps_filled"] == {"LBHD": 11}


@needs_c3d
@pytest.mark.slow  # reads every file of the set (the fast tests read a representative few)
@pytest.mark.mocap
def test_every_biomechzoo_file_reads():
    files = sorted((SHARED_GAIT / "biomechzoo").glob("*.c3d"))
    n_events = 0
    for f in files:
        m = M.read_c3d(f)
        assert m.fps == 100.0 and np.isfinite(m.joints3d).all()
        n_events += len(m.meta["events"])
    assert len(files) == 33 and n_events > 80


KINECT = ["subject10_Seq_1_Gen_M_GeometricPositions_N.csv", "subject10_Seq_3_Gen_M_GeometricPositions_AR.csv",
          "subject10_Seq_5_Gen_M_GeometricPositions_AL.csv", "subject11_Seq_2_Gen_F_GeometricPositions_N.csv"]


@needs_kinect
@pytest.mark.mocap
@pytest.mark.parametrize("name", KINECT)
def test_real_ucalgary_kinect(name):
    m = M.read_motion(SHARED_GAIT / "ucalgary" / name)
    assert m.skeleton == M.KINECT_V2 and m.fps == 30.0 and m.n_frames == 120 and m.meta["format"] == "table"
    _check_body(m, (0.6, 0.85))  # Kinect's Head joint is the head centre, Spine Base the pelvis
    z = m.joints3d[:, HIP, 2]
    assert z[0] > 3.5 and z[-1] < 2.5  # walking toward the sensor (camera space: Z = distance)
    assert abs(M.estimate_heading(m).mean_travel_deg() - 90) < 20  # toward -z
    assert _left_side(m) > 0.2 and _left_side(m, "left_knee", "right_knee") > 0.05


@needs_kinect
@pytest.mark.slow  # reads every file of the set (the fast tests read a representative few)
@pytest.mark.mocap
def test_every_ucalgary_trial_reads_with_the_left_side_left():
    files = sorted((SHARED_GAIT / "ucalgary").glob("*.csv"))
    sides = []
    for f in files:
        m = M.read_table(f)
        assert m.joints3d.shape == (120, N_MARKERS, 3)
        sides.append(_left_side(m))
    assert len(files) == 119 and np.mean(np.array(sides) > 0.1) > 0.9  # a few trials glitch (sideways jumps)
