"""scikit-learn's parameter protocol without importing scikit-learn: ``get_params``, ``set_params``, ``__repr__``.

:class:`MorphableModel <vision_motion.model.MorphableModel>` only needs the
estimator protocol (the constructor stores its keyword arguments, which
``get_params`` reads back), so ``sklearn.base.clone`` and grid searches work
on it; deriving from ``sklearn.base.BaseEstimator`` would import scikit-learn
(and scipy.stats, pandas) on every classification (measured by
``scripts/bench_startup.py``). The wrappers of :mod:`vision_motion.estimators`
still derive from scikit-learn.
"""
from __future__ import annotations

import inspect
from typing import Any


class ParamsMixin:
    """``get_params`` / ``set_params`` / ``__repr__`` read from the constructor's signature, as scikit-learn's ``BaseEstimator``."""

    @classmethod
    def _get_param_names(cls) -> list[str]:
        """Sorted names of the constructor's parameters (no ``*args``; ``**kwargs`` ignored)."""
        init = cls.__init__
        if init is object.__init__:
            return []
        params = [p for p in inspect.signature(init).parameters.values() if p.name != "self" and p.kind != p.VAR_KEYWORD]
        for p in params:
            if p.kind == p.VAR_POSITIONAL:
                raise RuntimeError(f"{cls.__name__} must name every parameter in the signature of __init__ (no *args)")
        return sorted(p.name for p in params)

    def get_params(self, deep: bool = True) -> dict[str, Any]:
        """The constructor's parameters as stored; with ``deep``, also ``name__sub`` of nested estimators."""
        out: dict[str, Any] = {}
        for key in self._get_param_names():
            value = getattr(self, key)
            if deep and hasattr(value, "get_params") and not isinstance(value, type):
                out.update((f"{key}__{k}", v) for k, v in value.get_params().items())
            out[key] = value
        return out

    def set_params(self, **params: Any) -> Any:
        """Set parameters (``name`` or ``name__sub`` of a nested estimator); returns ``self``.

        Raises
        ------
        ValueError
            A name that is not a parameter (as scikit-learn).
        """
        if not params:
            return self
        valid = self.get_params(deep=True)
        nested: dict[str, dict[str, Any]] = {}
        for key, value in params.items():
            key, delim, sub_key = key.partition("__")
            if key not in valid:
                raise ValueError(f"Invalid parameter {key!r} for estimator {self}. "
                                 f"Valid parameters are: {self._get_param_names()!r}.")
            if delim:
                nested.setdefault(key, {})[sub_key] = value
            else:
                setattr(self, key, value)
                valid[key] = value
        for key, sub in nested.items():
            valid[key].set_params(**sub)
        return self

    def __repr__(self) -> str:
        """``Name(param=value, ...)`` with the parameters that differ from their defaults (as scikit-learn prints)."""
        sig = inspect.signature(type(self).__init__).parameters
        changed = []
        for key, value in self.get_params(deep=False).items():
            default = sig[key].default
            if default is inspect.Parameter.empty or repr(value) != repr(default):
                changed.append(f"{key}={value!r}")
        return f"{type(self).__name__}({', '.join(changed)})"
