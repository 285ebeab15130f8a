"""vision_motion.evaluation (the paper set-up and report plumbing shared by scripts/paper/ and the benchmarks)."""
from __future__ import annotations

import json

import numpy as np

from vision_motion.evaluation import (
    PAPER_STYLES,
    PAPER_VIEWS,
    paper_prototypes,
    paper_test_patterns,
    paper_view_grid,
    report_parser,
    write_report_json,
)


def test_paper_prototypes_are_every_style_at_every_view_style_major():
    protos = paper_prototypes()
    assert len(protos) == len(PAPER_STYLES) * len(PAPER_VIEWS)
    expected = [(s, a, e) for s in PAPER_STYLES for a, e in PAPER_VIEWS]
    assert [(p.label, p.params["azimuth_deg"], p.params["elevation_deg"]) for p in protos] == expected


def test_paper_test_patterns_are_seeded_population_members_within_the_limit():
    a, b = paper_test_patterns(2, 5), paper_test_patterns(2, 5)
    assert [p.label for p in a] == [s for s in PAPER_STYLES for _ in range(2)]
    np.testing.assert_array_equal(np.stack([p.points for p in a]), np.stack([p.points for p in b]))
    views = np.array([[p.params["azimuth_deg"], p.params["elevation_deg"]] for p in paper_test_patterns(3, 7, styles=("walk",), limit=10.0)])
    assert np.all(np.abs(views) <= 10.0)
    assert not np.array_equal(np.stack([p.points for p in a]), np.stack([p.points for p in paper_test_patterns(2, 6)]))


def test_paper_view_grid_spans_the_limits_style_then_azimuth_then_elevation():
    grid = paper_view_grid(("walk", "run"), n=3, limit=20.0)
    views = [(p.label, p.params["azimuth_deg"], p.params["elevation_deg"]) for p in grid]
    assert views == [(s, a, e) for s in ("walk", "run") for a in (-20.0, 0.0, 20.0) for e in (-20.0, 0.0, 20.0)]


def test_report_parser_and_json(tmp_path):
    args = report_parser("Fig. X: a title.\n\nMore text.", "figx", "smaller run", seed=4).parse_args([])
    assert (args.quick, args.out, args.seed) == (False, "reports/figx", 4)
    assert not hasattr(report_parser("T.", "figx", "q").parse_args(["--quick"]), "seed")
    path = write_report_json(tmp_path / "a" / "b", "figx", {"x": [1, 2.5]}, indent=1)
    assert path == tmp_path / "a" / "b" / "figx.json"
    assert path.read_text() == json.dumps({"x": [1, 2.5]}, indent=1)
