"""Tests of vision_motion.bvh (BVH parsing, forward kinematics, the 12 points, heading).

The tests marked ``mocap`` read a few clips of ../shared/mocap (skipped when it is absent):

- Bandai-Namco Research Motion Dataset, CC BY-NC 4.0 (attribution, non-commercial use). Kobayashi et al.,
  "Motion Capture Dataset for Practical Use of AI-based Motion Editing and Stylization", arXiv:2306.08861 (2023).
- CMU Graphics Lab Motion Capture Database, subject 131: "The data used in this project was obtained from
  mocap.cs.cmu.edu. The database was created with funding from NSF EIA-0196217."
"""
from __future__ import annotations

import itertools
import json

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from conftest import SHARED_MOCAP
from vision_motion import bvh as B
from vision_motion import cli
from vision_motion.errors import InputError
from vision_motion.markers import HIP, MARKER_INDEX, MARKER_NAMES, N_MARKERS

# A hand-written file: three rotation orders (ZXY, XZY, ZYX), an End Site on each chain.
TINY = """HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT Chest
  {
    OFFSET 0 10 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    End Site
    {
      OFFSET 0 5 0
    }
  }
  JOINT Leg
  {
    OFFSET 2 0 0
    CHANNELS 3 Xrotation Zrotation Yrotation
    JOINT Knee
    {
      OFFSET 0 -4 0
      CHANNELS 3 Zrotation Yrotation Xrotation
      End Site
      {
        OFFSET 0 -4 0
      }
    }
  }
}
MOTION
Frames: 2
Frame Time: 0.04
1 2 3 0 0 0  90 0 0  90 0 0  0 0 0
0 0 0 0 0 90  90 90 0  90 90 0  0 0 0
"""

# Hand-computed world positions of Hips, Chest, Leg, Knee and the End Sites of Chest and Knee.
# Frame 1: root at (1,2,3); Chest Rz(90) turns its End Site (0,5,0) to (-5,0,0); Leg Rx(90) turns (0,-4,0) to (0,0,-4).
# Frame 2: root Ry(90) maps (x,y,z) -> (z,y,-x). Chest Rz(90)Rx(90): (0,5,0) -> Rx (0,0,5) -> Rz (0,0,5) -> Ry (5,0,0).
#          Leg (2,0,0) -> (0,0,-2); Leg Rx(90)Rz(90) (file order X, Z): (0,-4,0) -> Rz (4,0,0) -> Rx (4,0,0) -> Ry (0,0,-4).
TINY_EXPECTED = np.array(
    [
        [[1, 2, 3], [1, 12, 3], [3, 2, 3], [3, 2, -1], [-4, 12, 3], [3, 2, -5]],
        [[0, 0, 0], [0, 10, 0], [0, 0, -2], [0, 0, -6], [5, 10, 0], [0, 0, -10]],
    ],
    dtype=float,
)


def test_tiny_file_parses():
    data = B.parse_bvh(TINY)
    assert data.names == ("Hips", "Chest", "Leg", "Knee")
    assert [j.parent for j in data.joints] == [-1, 0, 0, 2]
    assert data.joints[2].channels == ("Xrotation", "Zrotation", "Yrotation")
    assert data.joints[1].end_site == (0.0, 5.0, 0.0) and data.joints[2].end_site is None
    assert data.motion.shape == (2, 15) and data.frame_time == 0.04 and data.fps == pytest.approx(25.0)
    assert list(data.channel_start()) == [0, 6, 9, 12]
    assert B.BvhData(data.joints, 0.0083333, data.motion).fps == 120.0
    assert B.BvhData(data.joints, 0.041, data.motion).fps == pytest.approx(1 / 0.041)  # not rounded


def test_tiny_forward_kinematics_hand_computed():
    fk = B.forward_kinematics(B.parse_bvh(TINY), end_sites=True)
    np.testing.assert_allclose(fk, TINY_EXPECTED, atol=1e-12)


def test_crlf_and_tabs_parse_the_same():
    messy = TINY.replace("\n", "\r\n").replace("  ", "\t")
    np.testing.assert_array_equal(B.forward_kinematics(B.parse_bvh(messy)), B.forward_kinematics(B.parse_bvh(TINY)))


@pytest.mark.parametrize("order", ["".join(p) for p in itertools.permutations("XYZ")])
def test_rotation_composition_matches_scipy_intrinsic(order, rng):
    angles = rng.uniform(-180, 180, size=(5, 3))
    # Root: 3 positions + 3 rotations; joint B: the same 3 rotations.
    chans = " ".join(f"{a}rotation" for a in order)
    rows = "\n".join(" ".join(f"{v:.12f}" for v in [0, 0, 0, *a, *a]) for a in angles)
    text = (
        "HIERARCHY\nROOT A\n{\n OFFSET 0 0 0\n CHANNELS 6 Xposition Yposition Zposition " + chans + "\n"
        " JOINT B\n {\n  OFFSET 1 2 3\n  CHANNELS 3 " + chans + "\n  End Site\n  {\n   OFFSET 0.5 -1 2\n  }\n }\n}\n"
        f"MOTION\nFrames: {len(angles)}\nFrame Time: 0.01\n{rows}\n"
    )
    data = B.parse_bvh(text)
    rot, _ = B.local_transforms(data)
    ref = Rotation.from_euler(order, angles, degrees=True).as_matrix()  # uppercase = intrinsic
    np.testing.assert_allclose(rot[:, 0], ref, atol=1e-12)
    np.testing.assert_allclose(rot[:, 1], ref, atol=1e-12)
    fk = B.forward_kinematics(data, end_sites=True)
    r = Rotation.from_euler(order, angles, degrees=True)
    b = r.apply([1, 2, 3])
    end = b + (r * r).apply([0.5, -1, 2])
    np.testing.assert_allclose(fk[:, 1], b, atol=1e-12)
    np.testing.assert_allclose(fk[:, 2], end, atol=1e-12)


def test_random_chain_matches_scipy_composition(rng):
    """A 4-joint chain with CMU-style (ZYX) and BN-style (ZXY, 6 channels) joints against scipy products."""
    orders = ["ZYX", "ZXY", "ZYX", "ZXY"]
    offsets = rng.normal(size=(4, 3))
    n = 7
    root_pos = rng.normal(size=(n, 3))
    angles = rng.uniform(-90, 90, size=(n, 4, 3))
    lines, values = ["HIERARCHY"], [[] for _ in range(n)]
    for j in range(4):
        kw = "ROOT" if j == 0 else "JOINT"
        lines += [f"{kw} J{j}", "{", "OFFSET " + " ".join(repr(float(v)) for v in offsets[j])]
        six = j % 2 == 1 or j == 0  # root and odd joints carry position channels (BN style: positions = OFFSET)
        chans = (["Xposition", "Yposition", "Zposition"] if six else []) + [f"{a}rotation" for a in orders[j]]
        lines.append(f"CHANNELS {len(chans)} " + " ".join(chans))
        for f in range(n):
            if six:
                values[f] += list(root_pos[f] if j == 0 else offsets[j])
            values[f] += list(angles[f, j])
    lines += ["End Site", "{", "OFFSET 0 1 0", "}"] + ["}"] * 4
    lines += ["MOTION", f"Frames: {n}", "Frame Time: 0.0333333"] + [" ".join(repr(float(x)) for x in v) for v in values]
    fk = B.forward_kinematics(B.parse_bvh("\n".join(lines)), end_sites=True)
    for f in range(n):
        pos, rot = root_pos[f], Rotation.from_euler(orders[0], angles[f, 0], degrees=True)
        np.testing.assert_allclose(fk[f, 0], pos, atol=1e-12)
        for j in range(1, 4):
            pos = pos + rot.apply(offsets[j])
            rot = rot * Rotation.from_euler(orders[j], angles[f, j], degrees=True)
            np.testing.assert_allclose(fk[f, j], pos, atol=1e-12)
        np.testing.assert_allclose(fk[f, 4], pos + rot.apply([0, 1, 0]), atol=1e-12)


def test_position_channels_replace_the_offset():
    text = TINY.replace("OFFSET 0 10 0\n    CHANNELS 3 Zrotation", "OFFSET 0 10 0\n    CHANNELS 4 Yposition Zrotation")
    rows = text.split("Frame Time: 0.04\n")[1].strip().splitlines()
    rows = [r.replace("  90", "  7 90", 1) for r in rows]  # Chest Yposition = 7 replaces OFFSET y = 10
    text = text.split("Frame Time: 0.04\n")[0] + "Frame Time: 0.04\n" + "\n".join(rows) + "\n"
    fk = B.forward_kinematics(B.parse_bvh(text))
    np.testing.assert_allclose(fk[0, 1], [1, 9, 3], atol=1e-12)  # root (1,2,3) + (0,7,0)


# --------------------------------------------------------------------------- 12 points, units, detection


def _skeleton_bvh(names: dict[str, str], *, root: str | None, frames: int = 3) -> tuple[str, np.ndarray]:
    """A star skeleton: every marker joint a child of the hip joint, offset i+1 along a fixed direction."""
    hip = names["hip"]
    others = [names[m] for m in MARKER_NAMES if m != "hip"]
    offsets = {nm: (float(i + 1), float(-i), 0.5 * i) for i, nm in enumerate(others)}
    body = [f"JOINT {nm}\n{{\nOFFSET {o[0]} {o[1]} {o[2]}\nCHANNELS 3 Zrotation Yrotation Xrotation\n"
            "End Site\n{\nOFFSET 0 1 0\n}\n}" for nm, o in offsets.items()]
    hip_block = f"{hip}\n{{\nOFFSET 0 90 0\nCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n" + "\n".join(body) + "\n}"
    if root:
        text = f"HIERARCHY\nROOT {root}\n{{\nOFFSET 0 0 0\nCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\nJOINT {hip_block}\n}}\n"
    else:
        text = f"HIERARCHY\nROOT {hip_block}\n"
    hip_pos = np.array([[10.0 * f, 90.0, -5.0 * f] for f in range(frames)])
    rows = []
    for f in range(frames):
        row = ([0.0] * 6 if root else []) + list(hip_pos[f]) + [0.0] * 3 + [0.0] * (3 * len(others))
        rows.append(" ".join(map(str, row)))
    text += f"MOTION\nFrames: {frames}\nFrame Time: 0.0333333\n" + "\n".join(rows) + "\n"
    expected = np.empty((frames, N_MARKERS, 3))
    for m in MARKER_NAMES:
        expected[:, MARKER_INDEX[m]] = hip_pos + (0 if m == "hip" else np.array(offsets[names[m]]))
    return text, expected


@pytest.mark.parametrize("skeleton, root", [(B.BN, "joint_Root"), (B.CMU_MAX, None)])
def test_read_bvh_detects_skeleton_units_and_credit(tmp_path, skeleton, root):
    text, expected = _skeleton_bvh(B.SKELETONS[skeleton], root=root)
    path = tmp_path / "clip.bvh"
    path.write_text(text)
    m = B.read_bvh(path)
    scale = 0.01 if skeleton == B.BN else 0.0254 / 0.45
    assert m.skeleton == skeleton and m.scale == pytest.approx(scale) and m.units == B.SKELETON_UNITS[skeleton][0]
    assert m.joint_names == tuple(B.SKELETONS[skeleton][n] for n in MARKER_NAMES)
    np.testing.assert_allclose(m.joints3d, expected * scale, atol=1e-12)
    assert m.fps == 30.0 and m.n_frames == 3 and m.source == str(path)  # Frame Time 0.0333333 -> exactly 30
    assert m.meta["credit"] == B.SKELETON_CREDITS[skeleton]["credit"]
    assert ("arXiv:2306.08861" if skeleton == B.BN else "NSF EIA-0196217") in m.meta["credit"]
    assert not m.joints3d.flags.writeable
    import vision_motion

    assert vision_motion.read_bvh is B.read_bvh


def test_custom_mapping_and_scale(tmp_path):
    names = {m: f"j_{m}" for m in MARKER_NAMES}
    text, expected = _skeleton_bvh(names, root=None)
    path = tmp_path / "c.bvh"
    path.write_text(text)
    with pytest.raises(InputError, match=r"skeleton: expected the joints of a known skeleton \(BN, CMU-MAX, CMU-MB\), got a skeleton of which BN lacks Head, UpperArm_L.*; CMU-MAX lacks Head, LeftShoulder.*; CMU-MB lacks Head, LeftArm.*Pass skeleton="):
        B.read_bvh(path)
    with pytest.raises(InputError, match=r"scale: expected metres per file unit for a custom skeleton, got None"):
        B.read_bvh(path, skeleton=names)
    m = B.read_bvh(path, skeleton=names, scale=0.001)
    assert m.skeleton == "custom" and "credit" not in m.meta
    np.testing.assert_allclose(m.joints3d, expected * 0.001, atol=1e-12)
    with pytest.raises(InputError, match=r"skeleton: expected a mapping with exactly the keys .* got a mapping with extra or missing keys head"):
        B.read_bvh(path, skeleton={k: v for k, v in names.items() if k != "head"}, scale=1.0)
    with pytest.raises(InputError, match=r"skeleton: expected the joints of the BN skeleton, got a file without Head, UpperArm_L"):
        B.read_bvh(path, skeleton="BN")


def test_head_offset_moves_along_the_neck_head_bone(tmp_path):
    """A chain Hips -> Neck -> Head with the neck bent 90 deg about z: the head bone points along -x."""
    text = (
        "HIERARCHY\nROOT Hips\n{\nOFFSET 0 0 0\nCHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation\n"
        "JOINT Neck\n{\nOFFSET 0 50 0\nCHANNELS 3 Zrotation Yrotation Xrotation\n"
        "JOINT Head\n{\nOFFSET 0 10 0\nCHANNELS 3 Zrotation Yrotation Xrotation\nEnd Site\n{\nOFFSET 0 1 0\n}\n}\n}\n}\n"
        "MOTION\nFrames: 1\nFrame Time: 0.1\n0 100 0 0 0 0 90 0 0 0 0 0\n"
    )
    data = B.parse_bvh(text)
    mapping = {m: "Hips" for m in MARKER_NAMES} | {"head": "Head"}
    base = B.motion_from_bvh(data, skeleton=mapping, scale=0.01)
    moved = B.motion_from_bvh(data, skeleton=mapping, scale=0.01, head_offset_m=0.1)
    np.testing.assert_allclose(base.joints3d[0, MARKER_INDEX["head"]], [-0.1, 1.5, 0], atol=1e-12)
    np.testing.assert_allclose(moved.joints3d[0, MARKER_INDEX["head"]], [-0.2, 1.5, 0], atol=1e-12)
    np.testing.assert_array_equal(np.delete(moved.joints3d, MARKER_INDEX["head"], axis=1), np.delete(base.joints3d, MARKER_INDEX["head"], axis=1))
    with pytest.raises(InputError, match=r"head_offset_m: expected a head joint with a parent bone of non-zero length, got joint 'Hips'"):
        B.motion_from_bvh(data, skeleton=mapping | {"head": "Hips"}, scale=0.01, head_offset_m=0.1)


def test_up_z_converts_to_y_up():
    pts = np.array([[1.0, 2.0, 3.0]])
    np.testing.assert_array_equal(B.to_world(pts, "z"), [[1.0, 3.0, -2.0]])
    # a proper rotation (det +1): handedness is kept
    m = np.stack([B.to_world(e, "z") for e in np.eye(3)])
    assert np.linalg.det(m) == pytest.approx(1.0)


# --------------------------------------------------------------------------- bad input


def test_missing_and_empty_file(tmp_path):
    with pytest.raises(InputError, match=r"path: expected an existing BVH file, got .*nope\.bvh\. Check the path"):
        B.read_bvh(tmp_path / "nope.bvh")
    (tmp_path / "e.bvh").write_bytes(b"")
    with pytest.raises(InputError, match=r"path: expected a non-empty BVH file"):
        B.read_bvh(tmp_path / "e.bvh")


def test_random_bytes_and_other_text(tmp_path, rng):
    p = tmp_path / "r.bvh"
    p.write_bytes(rng.integers(0, 256, 4000, dtype=np.uint8).tobytes())
    with pytest.raises(InputError, match=r"r\.bvh: expected a BVH (text )?file.*got .*Is this a BVH motion-capture file\?"):
        B.read_bvh(p)
    p.write_text("ply\nformat ascii 1.0\n")
    with pytest.raises(InputError, match=r"r\.bvh: expected a BVH file starting with 'HIERARCHY', got 'ply"):
        B.read_bvh(p)


def _with_frames(text: str, frames_line: str, rows: list[str]) -> str:
    head = text.split("Frames:")[0]
    return head + frames_line + "\nFrame Time: 0.04\n" + "\n".join(rows) + "\n"


TINY_ROWS = TINY.split("Frame Time: 0.04\n")[1].strip().splitlines()


@pytest.mark.parametrize(
    "frames_line, rows, pattern",
    [
        ("Frames: 3", TINY_ROWS, r"expected 3 frames of motion \(as 'Frames:' says\), got only 2 complete frames\. The file is truncated"),
        ("Frames: 2", [TINY_ROWS[0], TINY_ROWS[1][:12]], r"expected 2 frames of motion \(as 'Frames:' says\), got only 1 complete frames"),
        ("Frames: 2", [TINY_ROWS[0] + " 5", TINY_ROWS[1]], r"expected 15 values per frame \(the sum of the CHANNELS counts\), got 16 values in frame 1\. The HIERARCHY and MOTION"),
        ("Frames: 2", [TINY_ROWS[0], "1 2 3", TINY_ROWS[1]], r"expected 15 values per frame .*got 3 values in frame 2"),
        ("Frames: 0", [], r"expected at least one frame of motion, got Frames: 0\. The clip is empty"),
        ("Frames: two", TINY_ROWS, r"expected a whole number after 'Frames:' and a number after 'Frame Time:', got 'two'"),
    ],
)
def test_bad_motion_blocks(frames_line, rows, pattern):
    with pytest.raises(InputError, match=r"^clip\.bvh: " + pattern):
        B.parse_bvh(_with_frames(TINY, frames_line, rows), source="clip.bvh")


@pytest.mark.parametrize(
    "old, new, pattern",
    [
        ("CHANNELS 3 Zrotation Xrotation Yrotation", "CHANNELS 4 Zrotation Xrotation Yrotation",
         r"expected 4 channel names of Xposition, .* for joint 'Chest', got 'End'\. The CHANNELS count does not match"),
        ("CHANNELS 3 Zrotation Xrotation Yrotation", "CHANNELS 3 Zrotation Xrotation Wrotation", r"expected 3 channel names of .*got 'Wrotation'"),
        ("OFFSET 0 10 0", "OFFSET 0 ten 0", r"expected 3 numbers after OFFSET of joint 'Chest', got 'ten'"),
        ("MOTION\n", "", r"expected a MOTION block after the HIERARCHY, got no 'MOTION' line"),
    ],
)
def test_malformed_hierarchy(old, new, pattern):
    with pytest.raises(InputError, match=r"^x\.bvh: " + pattern):
        B.parse_bvh(TINY.replace(old, new, 1), source="x.bvh")


def test_truncated_hierarchy():
    with pytest.raises(InputError, match=r"^x\.bvh: expected .*got the end of the HIERARCHY block\. The file is truncated"):
        B.parse_bvh(TINY.split("JOINT Leg")[0] + "\nMOTION\nFrames: 1\nFrame Time: 0.1\n1 2 3\n", source="x.bvh")


# --------------------------------------------------------------------------- heading helper


def _straight_walker(yaw_deg: float, n: int = 90, fps: float = 30.0, speed: float = 1.2, sideways: float = 0.0) -> np.ndarray:
    """A rigid T-shaped body facing +x (left shoulder at -z) moving along +x (or +sideways deg to its left), then rotated."""
    body = np.zeros((N_MARKERS, 3))
    body[:, 1] = 1.0
    body[MARKER_INDEX["left_shoulder"]] = [0, 1.5, -0.2]
    body[MARKER_INDEX["right_shoulder"]] = [0, 1.5, 0.2]
    body[MARKER_INDEX["head"]] = [0, 1.7, 0]
    t = np.arange(n) / fps
    d = np.radians(sideways)
    path = np.stack([np.cos(d) * speed * t, np.zeros(n), -np.sin(d) * speed * t], axis=1)
    sway = 5.0 * np.sin(2 * np.pi * t / (31 / fps))  # trunk sway, period = the 31-frame smoothing window
    pts = np.stack([B.rotate_yaw(body, s) for s in sway]) + path[:, None, :]
    return B.rotate_yaw(pts, yaw_deg)


@pytest.mark.parametrize("yaw, sideways", [(0.0, 0.0), (30.0, 0.0), (-135.0, 90.0), (170.0, 180.0)])
def test_estimate_heading_of_rotated_straight_walk(yaw, sideways):
    pts = _straight_walker(yaw, sideways=sideways)
    h = B.estimate_heading(pts, 30.0)
    travel = yaw + sideways
    wrap = lambda a: (a + 180) % 360 - 180  # noqa: E731
    assert abs(wrap(h.mean_travel_deg() - travel)) < 1e-6
    inner = slice(h.window // 2, -(h.window // 2))
    np.testing.assert_allclose(wrap(h.facing_deg[inner] - yaw), 0, atol=0.5)
    assert np.abs(wrap(h.facing_raw_deg - yaw)).max() == pytest.approx(5.0, abs=0.1)  # the sway before smoothing
    assert abs(wrap(h.travel_vs_facing_deg() - sideways)) < 1e-6
    assert abs(h.heading_change_deg) < 0.5
    np.testing.assert_allclose(h.speed[h.window // 2 + 1 : -(h.window // 2) - 1], 1.2, rtol=1e-9)  # central differences of the full averages


def test_estimate_heading_follows_a_left_turn():
    n, fps = 120, 30.0
    yaw = np.linspace(0, 90, n)
    base = _straight_walker(0.0, n=n, speed=0.0)
    pts = np.stack([B.rotate_yaw(base[i], yaw[i]) for i in range(n)])
    h = B.estimate_heading(pts, fps)
    assert h.heading_change_deg == pytest.approx(90 - (90 / (n - 1)) * (h.window - 1), abs=1.0)
    assert np.isnan(h.travel_deg).all()  # standing: no travel direction


def test_rotate_yaw_is_counterclockwise_from_above():
    np.testing.assert_allclose(B.rotate_yaw(np.array([1.0, 0, 0]), 90), [0, 0, -1], atol=1e-15)
    np.testing.assert_allclose(B.rotate_yaw(np.array([2.0, 5, 0]), 180, about=np.array([1.0, 0, 0])), [0, 5, 0], atol=1e-15)


# --------------------------------------------------------------------------- CLI


def test_cli_import_bvh_writes_npz_and_json(tmp_path, capsys):
    text, expected = _skeleton_bvh(B.SKELETONS[B.BN], root="joint_Root", frames=4)
    src, out = tmp_path / "c.bvh", tmp_path / "c.tracks3d.npz"
    src.write_text(text)
    assert cli.main(["import-bvh", str(src), "-o", str(out), "--json", "--quiet"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["frames"] == 4 and info["skeleton"] == "BN" and info["fps"] == pytest.approx(30.0, rel=1e-5)
    assert info["duration_s"] == pytest.approx(3 / 30.0, rel=1e-5)
    step = np.hypot(0.10, 0.05)  # hip moves (10, 0, -5) cm per frame
    assert info["speed_mps"] == pytest.approx(step * 30.0, rel=1e-5)
    assert "arXiv:2306.08861" in info["credit"]
    m = B.load_motion3d(out)
    np.testing.assert_allclose(m.joints3d, expected * 0.01, atol=1e-12)
    assert m.skeleton == "BN" and m.meta["credit"] == B.SKELETON_CREDITS[B.BN]["credit"]
    with np.load(out, allow_pickle=False) as z:
        assert tuple(z["names"]) == MARKER_NAMES and json.loads(str(z["header_json"]))["kind"] == "motion3d"


@pytest.mark.parametrize("content", [b"", b"\x89PNG\r\n\x1a\n" + bytes(range(256)), TINY.replace("Frames: 2", "Frames: 9").encode()])
def test_cli_bad_input_exit_2_nothing_written(tmp_path, capsys, content):
    src, out = tmp_path / "bad.bvh", tmp_path / "bad.tracks3d.npz"
    src.write_bytes(content)
    assert cli.main(["import-bvh", str(src), "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and err.count("\n") == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.bvh"]


# --------------------------------------------------------------------------- real clips (../shared/mocap)

needs_mocap = pytest.mark.skipif(not SHARED_MOCAP.is_dir(), reason=f"motion-capture clips not found at {SHARED_MOCAP} (outside the project's CI)")

REAL = ["walk/dataset-2_walk_normal_001.bvh", "run/dataset-2_run_normal_001.bvh", "other/131_01.bvh"]


def _readme_table() -> dict[str, dict[str, float]]:
    rows = {}
    for line in (SHARED_MOCAP / "README.md").read_text().splitlines():
        cells = [c.strip().strip("`") for c in line.strip().strip("|").split("|")]
        if len(cells) == 9 and cells[0].endswith(".bvh"):
            rows[cells[0]] = {"skeleton": cells[1], "fps": float(cells[3]), "frames": int(cells[4]), "speed": float(cells[5]), "travel_vs_facing": float(cells[7])}
    return rows


@pytest.fixture(scope="module")
def real_clips():
    return {rel: B.read_bvh(SHARED_MOCAP / rel) for rel in REAL}


@pytest.mark.mocap
@needs_mocap
@pytest.mark.parametrize("rel", REAL)
def test_real_clip_matches_readme(rel, real_clips):
    m, row = real_clips[rel], _readme_table()[rel]
    assert m.skeleton == row["skeleton"]
    assert m.n_frames == row["frames"] and m.fps == row["fps"]
    s = B.motion_summary(m)
    assert s["speed_mps"] == pytest.approx(row["speed"], rel=0.10)
    wrap = (s["travel_vs_facing_deg"] - row["travel_vs_facing"] + 180) % 360 - 180
    assert abs(wrap) < 20
    assert m.meta["credit"] == B.SKELETON_CREDITS[m.skeleton]["credit"]


def _rest_length(data: B.BvhData, child: str) -> float:
    return float(np.linalg.norm(data.joints[data.names.index(child)].offset))


@pytest.mark.mocap
@needs_mocap
@pytest.mark.parametrize("rel", REAL)
def test_real_clip_bones_rigid_and_body_plausible(rel, real_clips):
    m = real_clips[rel]
    data = B.parse_bvh((SHARED_MOCAP / rel).read_text(), source=rel)
    mp = B.SKELETONS[m.skeleton]
    # parent -> direct child joints: their distance is the child's OFFSET in every frame
    for a, b in [("left_shoulder", "left_elbow"), ("right_elbow", "right_wrist"), ("left_knee", "left_ankle"), ("right_knee", "right_ankle")]:
        assert data.joints[data.names.index(mp[b])].parent == data.names.index(mp[a])
        length = np.linalg.norm(m.joints3d[:, MARKER_INDEX[a]] - m.joints3d[:, MARKER_INDEX[b]], axis=1)
        np.testing.assert_allclose(length, _rest_length(data, mp[b]) * m.scale, rtol=1e-6)
        assert 0.15 < length[0] < 0.6
    hip_y = m.joints3d[:, HIP, 1]
    head_above = m.joints3d[:, MARKER_INDEX["head"], 1] - hip_y
    assert 0.8 <= np.median(hip_y) <= 1.1
    # The CMU-MAX 'Head' joint sits at the base of the skull, 7.2 units = 0.41 m above the root at rest;
    # the BN 'Head' joint 0.48 m above 'Hips'.
    assert (0.35 if m.skeleton == B.CMU_MAX else 0.4) <= np.median(head_above) <= 0.8
    ankle_y = m.joints3d[:, MARKER_INDEX["left_ankle"], 1]
    assert np.median(ankle_y) < 0.25 and ankle_y.min() < 0.15


@pytest.mark.mocap
@needs_mocap
def test_real_walk_heading_is_straight_and_forward(real_clips):
    h = B.estimate_heading(real_clips[REAL[0]])
    assert abs(h.heading_change_deg) < 10
    assert abs(h.travel_vs_facing_deg()) < 10
    # performer's left is the -z side of the travel direction: left shoulder to the left of the hip path
    m = real_clips[REAL[0]]
    yaw = np.radians(h.mean_travel_deg())
    left_dir = np.array([-np.sin(yaw), 0, -np.cos(yaw)])  # +90 deg from the travel direction
    side = (m.joints3d[:, MARKER_INDEX["left_shoulder"]] - m.joints3d[:, MARKER_INDEX["right_shoulder"]]) @ left_dir
    assert np.median(side) > 0.2


@pytest.mark.mocap
@needs_mocap
def test_real_left_turn_turns_left_by_the_readme_angle():
    """README: heading change = last minus first frame of the shoulder-line facing, + = left turn."""
    rel = "other/dataset-2_walk-turn-left_normal_001.bvh"
    readme = float(next(ln for ln in (SHARED_MOCAP / "README.md").read_text().splitlines() if rel in ln).split("|")[7])
    h = B.estimate_heading(B.read_bvh(SHARED_MOCAP / rel))
    assert h.facing_raw_deg[-1] - h.facing_raw_deg[0] == pytest.approx(readme, abs=1.0)
    assert 75 < h.heading_change_deg < 110  # stride-averaged: without the trunk sway of the end frames
