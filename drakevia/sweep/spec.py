"""The sweep file: a base KickSpec, its axes, and an optional re-plan stage.

A sweep file (YAML or JSON) reads::

    base: {experiment: 1-a}          # or a KickSpec mapping, or {config: kick.yaml};
                                     # {experiment: 2-a, solver: {time_limit_s: 20}} overrides fields
    axes:                            # the cases are the Cartesian product of the axes
      ball.distance_m: {from: 0.03, to: 0.12, num: 10}
      ball.lateral_m: [-0.113, -0.083, -0.053]
      impact.kind:                   # an axis with linked fields, zipped with its values
        values: [ground, air]
        with: {impact.foot_angle_deg: [0, 45], impact.contact_angle_deg: [0, 45]}
    replan: {scale: [0.3, 0.5, 0.7]} # optional: re-plan each successful plan (Eq. 10)
    warm_start: true                 # optional: start each plan from its nearest solved neighbour

Instead of ``axes``, ``cases`` may list the cases, each a mapping of dotted names to
values. Every name is a KickSpec field by its dotted name; a bad name or value is
reported with the field (and the case) it belongs to.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from drakevia import _coerce as _c
from drakevia.errors import InputError

__all__ = ["MAX_CASES", "Axis", "SweepSpec", "field_names"]

_PARTS = ("ball", "impact", "limits", "sip", "solver")
#: The most cases a sweep file may name (axes' product or list): every case is expanded and validated
#: before anything runs, and num: 10^9 ran the machine out of memory doing that.
MAX_CASES = 100_000
_TOP_KEYS = ("base", "axes", "cases", "replan", "keep_samples", "warm_start")


def field_names() -> list[str]:
    """Every KickSpec field a sweep may vary, by dotted name (``ball.distance_m``, ``tf_s``, ...)."""
    from drakevia.planning.spec import KickSpec

    names = []
    for f in dataclasses.fields(KickSpec):
        if f.name in _PARTS:
            sub = type(getattr(KickSpec(), f.name))
            names += [f"{f.name}.{g.name}" for g in dataclasses.fields(sub)]
        else:
            names.append(f.name)
    return names


def _check_name(where: str, name: Any) -> str:
    if not isinstance(name, str) or name not in field_names():
        names = field_names()
        hint = _c.did_you_mean(name, names)
        raise InputError(where, name, f"a KickSpec field by its dotted name{hint}, one of {', '.join(names)}")
    return name


def _values(where: str, raw: Any) -> tuple[Any, ...]:
    """An axis's values: a list, or {from, to, num} (num evenly spaced values, both ends included)."""
    if isinstance(raw, list):
        if len(raw) > MAX_CASES:
            raise InputError(where, f"{len(raw)} values", f"at most {MAX_CASES} values (MAX_CASES)")
        return tuple(raw)
    if isinstance(raw, dict) and set(raw) == {"from", "to", "num"}:
        num = raw["num"]
        if not isinstance(num, int) or isinstance(num, bool) or not 0 <= num <= MAX_CASES:
            raise InputError(f"{where}.num", num, f"a whole number in [0, {MAX_CASES}] (MAX_CASES)")
        lo, hi = (_c.number(f"{where}.{end}", raw[end]) for end in ("from", "to"))
        if num == 1:
            return (lo,)
        # Rounded to 12 digits so that 0.03 + k * step prints (and hashes) as the number meant.
        return tuple(round(lo + (hi - lo) * k / (num - 1), 12) for k in range(num))
    raise InputError(where, raw,
                     "a list of values, {from: A, to: B, num: N}, or {values: [...], with: {...}}")


@dataclass(frozen=True)
class Axis:
    """One axis of the product: ``names[0]`` is the axis, the others follow its values (zipped).

    values: one tuple per point of the axis, a value for each of ``names``.
    """

    names: tuple[str, ...]
    values: tuple[tuple[Any, ...], ...]

    @classmethod
    def parse(cls, name: Any, raw: Any) -> Axis:
        """Validate one entry of the sweep file's ``axes`` mapping.

        Args:
            name: the axis's key, a KickSpec field by its dotted name.
            raw: its values: a list, ``{from, to, num}``, or ``{values: [...], with: {field: [...]}}``
                (linked fields that follow the axis's values).

        Returns:
            The axis, one tuple of values per point.

        Raises:
            InputError: an unknown field, malformed values, or linked lists of another length.
        """
        where = f"axes.{name}"
        name = _check_name(where, name)
        if isinstance(raw, dict) and "values" in raw:
            unknown = set(raw) - {"values", "with"}
            if unknown:
                raise InputError(where, sorted(unknown), "only the keys 'values' and 'with'")
            main = _values(f"{where}.values", raw["values"])
            linked = raw.get("with") or {}
            if not isinstance(linked, dict):
                raise InputError(f"{where}.with", linked, "a mapping of dotted field names to value lists")
            names, columns = [name], [main]
            for other, vals in linked.items():
                names.append(_check_name(f"{where}.with.{other}", other))
                col = _values(f"{where}.with.{other}", vals)
                if len(col) != len(main):
                    raise InputError(f"{where}.with.{other}", list(col),
                                     f"{len(main)} values, one per value of {name}")
                columns.append(col)
            if len(set(names)) != len(names):
                raise InputError(f"{where}.with", names, "each field once")
            return cls(tuple(names), tuple(zip(*columns)))
        return cls((name,), tuple((v,) for v in _values(where, raw)))


@dataclass(frozen=True)
class SweepSpec:
    """A parsed sweep file.

    Attributes:
        base: the base KickSpec as a plain mapping (``KickSpec.to_dict()``).
        axes: the product's axes (empty when ``cases`` lists the cases).
        cases: an explicit list of cases (dotted name -> value), or None for the product.
        replan_scales: re-plan each successful plan at these impact velocity factors.
        keep_samples: store each plan with its verification-grid samples (about 0.5 MB
            compressed); False keeps X, the impact and the limits only.
        warm_start: start each plan from the X of its nearest solved neighbour (the rows
            record it; a failed warm start is re-run cold), as ``--warm-start`` does.
    """

    base: dict[str, Any]
    axes: tuple[Axis, ...] = ()
    cases: tuple[dict[str, Any], ...] | None = None
    replan_scales: tuple[float, ...] = ()
    keep_samples: bool = True
    warm_start: bool = False

    @property
    def columns(self) -> list[str]:
        """The input columns, axes first in their order (the maps use the first two)."""
        if self.cases is None:
            return [n for axis in self.axes for n in axis.names]
        seen: dict[str, None] = {}
        for case in self.cases:
            seen.update(dict.fromkeys(case))
        return list(seen)

    def to_dict(self) -> dict[str, Any]:
        """A JSON-able description (stored in the store's meta table)."""
        return {"base": self.base, "axes": [{"names": list(a.names), "values": [list(v) for v in a.values]}
                                            for a in self.axes],
                "cases": None if self.cases is None else [dict(c) for c in self.cases],
                "replan_scales": list(self.replan_scales), "keep_samples": self.keep_samples,
                "warm_start": self.warm_start}

    @classmethod
    def from_dict(cls, data: Any, root: Path | None = None) -> SweepSpec:
        """Validate a sweep file's mapping; ``root`` resolves a relative ``base.config`` path."""
        if not isinstance(data, dict):
            raise InputError("sweep file", type(data).__name__,
                             "a mapping with 'base' and 'axes' (or 'cases')")
        data = dict(data)
        if "replan.scale" in data:  # the spelling: replan.scale: [...]
            data.setdefault("replan", {})
            data["replan"] = {**(data["replan"] or {}), "scale": data.pop("replan.scale")}
        unknown = sorted(set(data) - set(_TOP_KEYS))
        if unknown:
            hint = _c.did_you_mean(unknown[0], _TOP_KEYS)
            raise InputError(unknown[0], data[unknown[0]], f"a sweep key{hint}: " + ", ".join(_TOP_KEYS))
        base = _base(data.get("base"), root)
        if "axes" in data and "cases" in data:
            raise InputError("cases", "given with axes",
                             "either 'axes' (a product) or 'cases' (a list), not both")
        axes: tuple[Axis, ...] = ()
        cases = None
        if "cases" in data:
            raw = data["cases"]
            if not isinstance(raw, list) or len(raw) > MAX_CASES:
                raise InputError("cases", raw if not isinstance(raw, list) else f"{len(raw)} cases",
                                 f"a list of at most {MAX_CASES} mappings from dotted field names to values")
            for i, case in enumerate(raw):
                if not isinstance(case, dict):
                    raise InputError(f"cases[{i}]", case, "a mapping from dotted field names to values")
                for name in case:
                    _check_name(f"cases[{i}].{name}", name)
            cases = tuple(dict(c) for c in raw)
        else:
            raw = data.get("axes")
            if not isinstance(raw, dict) or not raw:
                raise InputError("axes", raw, "a mapping of at least one dotted field name to its values")
            axes = tuple(Axis.parse(name, values) for name, values in raw.items())
            names = [n for a in axes for n in a.names]
            dup = sorted({n for n in names if names.count(n) > 1})
            if dup:
                raise InputError("axes", dup, "each field on one axis only")
            count = math.prod(len(a.values) for a in axes)
            if count > MAX_CASES:
                raise InputError("axes", f"{' x '.join(str(len(a.values)) for a in axes)} = {count} cases",
                                 f"at most {MAX_CASES} cases (MAX_CASES): split the sweep into several files "
                                 "(--append adds them to one store)")
        keep = _c.boolean("keep_samples", data.get("keep_samples", True))  # as a spec's switches are read
        warm = _c.boolean("warm_start", data.get("warm_start", False))
        return cls(base, axes, cases, _scales(data.get("replan")), keep, warm)

    @classmethod
    def load(cls, path: str | Path) -> SweepSpec:
        """Read and validate a sweep file (YAML or JSON; read as a spec file is: ``read_document``)."""
        from drakevia._documents import read_document

        path = Path(path)
        data = read_document(path, "sweep file", what="YAML or JSON")
        if data is None:
            raise InputError("sweep file", path, "a mapping with 'base' and 'axes' (or 'cases'); "
                             "the file is empty")
        return cls.from_dict(data, root=path.parent)


def _base(raw: Any, root: Path | None) -> dict[str, Any]:
    from drakevia.planning.experiments import experiment_spec
    from drakevia.planning.spec import KickSpec

    if raw is None:
        return KickSpec().to_dict()
    if isinstance(raw, str):
        raw = {"experiment": raw}
    if not isinstance(raw, dict):
        raise InputError("base", raw,
                         "an experiment name, {experiment: NAME}, {config: FILE} or a KickSpec mapping")
    if "config" in raw:
        if set(raw) != {"config"}:
            raise InputError("base", raw,
                             "{config: FILE} alone (put changes in the file, or vary them on an axis)")
        path = Path(str(raw["config"]))
        spec = KickSpec.load(path if path.is_absolute() or root is None else root / path)
    elif "experiment" in raw and raw["experiment"] is not None:
        # an experiment, with any other keys overriding its fields: {experiment: 2-a, solver: {...}}
        data = experiment_spec(str(raw["experiment"])).to_dict()
        for key, value in raw.items():
            if key != "experiment":
                merge = isinstance(data.get(key), dict) and isinstance(value, dict)
                data[key] = {**data[key], **value} if merge else value
        spec = KickSpec.from_dict(data)
    else:
        spec = KickSpec.from_dict(raw)
    # Every case is a different kick: the base's experiment name would mislabel it.
    return spec.replace(experiment=None).to_dict()


def _scales(raw: Any) -> tuple[float, ...]:
    if raw is None:
        return ()
    if not isinstance(raw, dict) or set(raw) != {"scale"}:
        raise InputError("replan", raw, "{scale: [factors in (0, 2]]}")
    values = raw["scale"] if isinstance(raw["scale"], list) else [raw["scale"]]
    out = []
    for i, s in enumerate(values):
        if isinstance(s, bool) or not isinstance(s, (int, float)) or not 0.0 < float(s) <= 2.0:
            raise InputError(f"replan.scale[{i}]", s, "a factor in (0, 2] of the plan's impact velocity")
        out.append(float(s))
    if len(set(out)) != len(out):
        raise InputError("replan.scale", out, "each factor once")
    return tuple(out)
