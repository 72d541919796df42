"""Certificate: what the branch and bound proved about one trajectory, per constraint family.

Signed slack of a row g with limits [lb, ub]: s(t) = max(lb - g(t), g(t) - ub), in the
row's unit; s <= 0 inside the limits. A family's ``bound`` is a proven upper bound of
max over its rows and over t in [0, tf] of s(t): ``bound <= 0`` proves every limit of
the family for all t. ``sampled`` is the largest slack found at sample points (a lower
bound of the true maximum), so ``bound - sampled`` is how tight the proof is.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any

from drakevia.errors import SchemaError

__all__ = ["Certificate", "FamilyBound"]


@dataclass(frozen=True)
class FamilyBound:
    """The proof for one constraint family.

    Attributes:
        family: family name (``drakevia.planning.constraints.FAMILIES``).
        unit: the rows' unit (rad, N m, m, N).
        bound: proven upper bound of the signed slack over the family's rows and [0, tf].
        sampled: a slack value the row provably reaches (the inner side of the enclosures): a lower
            bound of the true maximum.
        worst_row: name of the row holding ``bound``.
        intervals: sub-intervals of [0, tf] whose enclosures make the bound (leaves of the search).
        proven: ``bound <= feasibility`` (the certificate's): every limit of the family holds for
            all t in [0, tf], to that tolerance.
    """

    family: str
    unit: str
    bound: float
    sampled: float
    worst_row: str
    intervals: int
    proven: bool

    @property
    def margin(self) -> float:
        """Proven distance to the nearest limit (>= 0 when proven), in the family's unit."""
        return -self.bound


@dataclass(frozen=True)
class Certificate:
    """Per-family proofs that the limits hold for all t in [0, tf].

    Attributes:
        families: one FamilyBound per family present in the problem.
        proven: every family proven.
        feasibility: tolerance of "proven" in each row's unit (the plan's sip.tolerance; 0: exact).
        intervals: leaves of the search (sub-intervals of [0, tf] enclosed), all families.
        rounds: enclosure passes of the branch and bound.
        degree: degree of the Taylor models in t.
        wall_s: wall time of the certificate (s).
        failed_t_s: midpoints of the leaves whose bound is above a limit not already violated
            at a sample (where an SIP loop should add grid points), sorted.
        notes: anything the search could not finish (budget reached).
    """

    families: tuple[FamilyBound, ...]
    proven: bool
    feasibility: float
    intervals: int
    rounds: int
    degree: int
    wall_s: float
    failed_t_s: tuple[float, ...] = ()
    notes: tuple[str, ...] = field(default_factory=tuple)

    def __post_init__(self) -> None:
        if self.proven != all(f.proven for f in self.families):
            raise SchemaError("certificate.proven", self.proven, "the conjunction of its families' proven")
        for f in self.families:
            if f.proven != (f.bound <= self.feasibility) or f.bound < f.sampled:
                raise SchemaError(f"certificate.{f.family}", (f.bound, f.sampled, f.proven),
                                  "bound >= sampled and proven == (bound <= feasibility)")

    def family(self, name: str) -> FamilyBound:
        """The FamilyBound of family ``name``."""
        for f in self.families:
            if f.family == name:
                return f
        raise KeyError(name)

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict (the format ``from_dict`` reads)."""
        out = asdict(self)
        out["families"] = [asdict(f) for f in self.families]
        out["failed_t_s"], out["notes"] = list(self.failed_t_s), list(self.notes)
        return out

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Certificate:
        """Inverse of ``to_dict``; raises SchemaError on a malformed dict."""
        try:
            fams = tuple(FamilyBound(**{**f, "bound": float(f["bound"]), "sampled": float(f["sampled"])})
                         for f in data["families"])
            return cls(families=fams, proven=bool(data["proven"]), feasibility=float(data["feasibility"]),
                       intervals=int(data["intervals"]),
                       rounds=int(data["rounds"]), degree=int(data["degree"]), wall_s=float(data["wall_s"]),
                       failed_t_s=tuple(float(t) for t in data.get("failed_t_s", ())),
                       notes=tuple(str(s) for s in data.get("notes", ())))
        except (KeyError, TypeError, ValueError) as exc:
            raise SchemaError("certificate", f"malformed ({exc!r})",
                              "a Certificate.to_dict() object") from None

    def summary(self) -> str:
        """A plain-text table, one line per family."""
        lines = [(f"{'family':16s} {'bound':>12s} {'sampled':>12s} {'margin':>12s} {'unit':5s} "
                 f"{'intervals':>9s}  {'':10s} worst row")]
        for f in self.families:
            lines.append(f"{f.family:16s} {f.bound:12.4e} {f.sampled:12.4e} {f.margin:12.4e} {f.unit:5s} "
                         f"{f.intervals:9d}  {'proven' if f.proven else 'NOT PROVEN':10s} {f.worst_row}")
        verdict = "certified" if self.proven else "NOT certified"
        lines.append(f"{verdict} for all t in [0, tf] (proven: bound <= {self.feasibility:g} in each row's "
                     f"unit; default the plan's sip.tolerance): {self.intervals} intervals, {self.rounds} "
                     f"rounds, Taylor degree {self.degree}, {1e3 * self.wall_s:.1f} ms")
        if self.failed_t_s:
            shown = ", ".join(f"{t:.4f}" for t in self.failed_t_s[:8])
            more = f" (+{len(self.failed_t_s) - 8} more)" if len(self.failed_t_s) > 8 else ""
            lines.append(f"unproven near t = {shown}{more} s")
        lines += list(self.notes)
        return "\n".join(lines)
