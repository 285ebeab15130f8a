"""Research variants kept out of the product API, to repeat the comparisons behind its defaults.

Not exported at the package's top level; import the submodules directly:

- :mod:`vision_motion.experimental.gaps`: the gap-filling methods the product
  does not use (``"auto"``, ``"lowrank"``, ``"pchip"``, ``"linear"``) beside its
  own (``scripts/bench_tracking.py`` measures them);
- :mod:`vision_motion.experimental.symmetry`: the hip rules ``"regress"`` and
  ``"interpolate"`` beside the product's validated regression
  (``scripts/bench_symmetry.py --hip-rule``);
- :mod:`vision_motion.experimental.align`: the phase alignment by the
  correspondence cost (eq. 12) instead of the L2 distance.
"""
from __future__ import annotations

__all__ = ["gaps", "symmetry", "align"]
