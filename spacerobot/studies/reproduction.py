"""Sec. 4.3 as a reproduction: the variants ``case1`` / ``case2`` run, the outcome the
dissertation expects of each, and the outcome observed.

Each :class:`Variant` changes the shipped scenario (``unknown-case1`` or
``unknown-case2``: the decoupled tracking law with the measured tip
accelerations and the full modification of the vibration control, Eqs.
4.53-4.54a-c) in one respect and carries what the dissertation says of that
configuration. :func:`judge` compares a run with that expectation. A claim
that does not reproduce is a finding, not a failure: the command's exit
status depends only on the project's own defaults (``Variant.default``) and
on every run reaching an outcome (:func:`exit_status`).
"""

from __future__ import annotations

from dataclasses import dataclass

from spacerobot.simulation import DIVERGED, FINISHED, RICCATI_FAILED, SINGULAR
from spacerobot.simulation.metrics import Docking, bursting, rigid_forces, true_outcome

__all__ = [
    "Variant",
    "VARIANTS",
    "Judgement",
    "judge",
    "judge_known",
    "exit_status",
    "format_table",
    "EXPECTATIONS",
]

#: What a variant can expect of its run: docks (Docking's tolerances at the end),
#: unstable (the run stops: divergence, Riccati failure, singular matrix), bursts
#: (metrics.bursting), docks without bursts.
EXPECTATIONS = ("docks", "unstable", "bursts", "docks without bursts")


@dataclass(frozen=True)
class Variant:
    """One configuration of Sec. 4.3 and the dissertation's claim about it.

    Attributes
    ----------
    label : str
        Name of the run (and of its output folder).
    changes : dict
        Scenario overrides applied to the shipped ``unknown-caseN``.
    expected : str
        One of :data:`EXPECTATIONS`.
    claim : str
        Where the expectation comes from.
    default : bool
        One of the project's own defaults: the command fails (exit status 1)
        if it does not meet its expectation.
    """

    label: str
    changes: dict
    expected: str
    claim: str
    default: bool = False

    def __post_init__(self):
        if self.expected not in EXPECTATIONS:
            raise ValueError(f"expected = {self.expected!r}: expected one of {EXPECTATIONS}")


#: The Chapter 4 variants of ``case1`` / ``case2``, in the order they run.
VARIANTS = (
    Variant(
        "full-modification",
        {},
        "docks",
        "Sec. 4.2.3 derives the full modification (Eqs. 4.53, 4.54a-c) and reports it stable; "
        "the shipped scenario",
        default=True,
    ),
    Variant(
        "full-no-tip-acceleration",
        {"tracking.tip_acceleration": "none"},
        "docks",
        "the shipped scenario without the measured tip accelerations of Sec. 4.1.2 (their role)",
        default=True,
    ),
    Variant(
        "mass-only",
        {"vibration.modification": "mass"},
        "docks",
        'Sec. 4.2.3: the mass-only design (Eq. 4.55) "still is able to produce good system '
        'performance"',
    ),
    Variant(
        "mass-only-no-tip-acceleration",
        {"vibration.modification": "mass", "tracking.tip_acceleration": "none"},
        "docks",
        "the same claim, without the measured tip accelerations",
    ),
    Variant(
        "naive-vibration",
        {"vibration.law": "naive"},
        "unstable",
        "Sec. 4.2.2: the naive discrete vibration control (Eqs. 4.43-4.48) goes unstable",
    ),
    Variant(
        "original-discrete",
        {"tracking.law": "original"},
        "bursts",
        "Sec. 4.1.1, Fig. 4.1: the original law (Eqs. 4.4, 4.9, 4.10) bursts in discrete time",
    ),
    Variant(
        "original-continuous",
        {"tracking.law": "original", "simulation.continuous": True},
        "docks without bursts",
        "Fig. 4.1 (solid): in continuous time it does not burst",
    ),
)

#: The label of the Chapter 3 run in ``case1`` / ``case2``.
KNOWN_TARGET = "known-target"


@dataclass(frozen=True)
class Judgement:
    """A run against its expectation.

    Attributes
    ----------
    label, expected, claim : str
        From the variant.
    observed : str
        What the run did, in words.
    agrees : bool
        Whether that meets the expectation.
    default : bool
        From the variant.
    ran : bool
        Whether the run reached an outcome (False: it raised or was interrupted).
    """

    label: str
    expected: str
    claim: str
    observed: str
    agrees: bool
    default: bool
    ran: bool = True


def _observed(result):
    """(kind, words, bursting) of a Chapter 4 run; kind is "docks", "finished" or "fails"."""
    F_rigid, names = rigid_forces(result)
    b = bursting(F_rigid, names=names)
    if result.status in (DIVERGED, RICCATI_FAILED, SINGULAR):
        return "fails", f"fails: {result.message}", b
    if result.status != FINISHED:
        return "interrupted", result.message, b
    e = true_outcome(result)[0]
    docked = Docking().docked(result)
    head = (
        f"docks (|e| {max(abs(e[0]), abs(e[1])):.1e} m, {abs(e[2]):.1e} rad)"
        if docked
        else f"finishes undocked (|e| {max(abs(e[0]), abs(e[1])):.2g} m, {abs(e[2]):.2g} rad)"
    )
    return ("docks" if docked else "finished"), f"{head}; force {b.describe()}", b


def judge(variant: Variant, result) -> Judgement:
    """The outcome of a Chapter 4 run of `variant` against the dissertation's expectation."""
    kind, words, b = _observed(result)
    expected = variant.expected
    if kind == "interrupted":
        return Judgement(
            variant.label, expected, variant.claim, words, False, variant.default, ran=False
        )
    agrees = {
        "docks": kind == "docks",
        "unstable": kind == "fails",
        "bursts": kind in ("docks", "finished") and b.verdict == "bursts",
        "docks without bursts": kind == "docks" and b.verdict != "bursts",
    }[expected]
    return Judgement(variant.label, expected, variant.claim, words, agrees, variant.default)


def judge_known(summary) -> Judgement:
    """The Chapter 3 run (plan, design, nonlinear check) against its expectation."""
    ok = bool(summary.get("success"))
    nl = summary.get("nonlinear", {})
    words = (
        f"plans (cost {summary['plan']['cost']:.5g}) and controls "
        f"(nonlinear vs first order, elastic {nl.get('max_mismatch_elastic', float('nan')):.2g})"
        if ok
        else f"fails: {summary.get('message', '')}"
    )
    return Judgement(
        KNOWN_TARGET,
        "plans and controls",
        "Secs. 3.1-3.4: optimal plan, inverse dynamics, perturbation control",
        words,
        ok,
        True,
    )


def exit_status(judgements):
    """0 when every default agrees and every run reached an outcome, else 1."""
    ok = all(j.ran for j in judgements) and all(j.agrees for j in judgements if j.default)
    return 0 if ok else 1


def format_table(judgements, extra=None):
    """The closing table: expected against observed, with `extra` columns per label.

    `extra` maps a label to a dict of column name -> text (e.g. forces, wall time).
    """
    extra = extra or {}
    names = []
    for cells in sorted(extra.values(), key=len, reverse=True):  # the fullest row's order first
        names += [k for k in cells if k not in names]
    head = ("run", "default", "expected", "observed", "agrees", *names)
    rows = [head]
    for j in judgements:
        cells = extra.get(j.label, {})
        rows.append(
            (
                j.label,
                "yes" if j.default else "",
                j.expected,
                j.observed,
                "yes" if j.agrees else ("NO" if j.ran else "did not run"),
                *[cells.get(k, "-") for k in names],
            )
        )
    widths = [max(len(str(r[i])) for r in rows) for i in range(len(head))]
    return "\n".join("  ".join(str(c).ljust(w) for c, w in zip(r, widths)).rstrip() for r in rows)
