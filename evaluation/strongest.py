"""The strongest classical controller with a policy's information, and the policy's own base row.

A learned residual is judged against the best classical controller that knows what the policy
knows, not only against the paper's Design 1:

* a policy **without preview** (its observation holds the reference and its rate now, nothing
  ahead) is compared with the best of :data:`NO_PREVIEW_ROWS`: ``design1``, ``design1_tuned``,
  ``design1_adaptive``;
* a policy **with preview** (reference samples ahead, ``force_ref_preview_k``, or the next
  jump, ``next_jump``, in its observation names) with the best of :data:`PREVIEW_ROWS`: the
  same plus ``design1_preview`` (the jump rule) and ``design1_preview_ff`` (+ the ZPETC
  feedforward); a controller that sees ahead may ignore it, so the rows without preview
  compete too.

"Best" is measured, on the run itself: the candidate with the lowest mean over the run's rows
of the mean rms over plants (:func:`strongest_row`, the verdict's overall figure).  The
benchmark's ``--policy`` runs the candidates of the policy's information by default
(:func:`default_rows`) and the policy's own base controller as the row :data:`BASE_ID` (its
``env_kwargs["base"]`` on the preset's nominal model, the residual held at zero).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from typing import Any

from pneumatic_env.signals import sees_ahead

__all__ = ["NO_PREVIEW_ROWS", "PREVIEW_ROWS", "BASE_ID", "observation_has_preview", "policy_has_preview",
           "candidate_rows", "default_rows", "strongest_row"]

#: the classical rows that need no preview of the reference
NO_PREVIEW_ROWS: tuple[str, ...] = ("design1", "design1_tuned", "design1_adaptive")
#: the classical rows for a policy with preview: the rows above and the preview controllers
PREVIEW_ROWS: tuple[str, ...] = NO_PREVIEW_ROWS + ("design1_preview", "design1_preview_ff")
#: the benchmark row of the policy's own base controller (zero residual)
BASE_ID = "policy_base"


def observation_has_preview(names: Iterable[str]) -> bool:
    """True if an observation with these entry names shows the reference ahead of now
    (:func:`pneumatic_env.signals.sees_ahead`: a preview sample or the next jump).
    """
    return sees_ahead(names)


def policy_has_preview(policy: Any) -> bool:
    """Whether a loaded policy's observation shows the reference ahead (its residual env's names)."""
    from agents.policy import policy_layout

    return policy_layout(policy.env_kwargs).sees_ahead


def candidate_rows(preview: bool) -> tuple[str, ...]:
    """The classical rows a policy with (``preview``) or without preview is compared with."""
    return PREVIEW_ROWS if preview else NO_PREVIEW_ROWS


def default_rows(preview: bool, available: Sequence[str]) -> list[str]:
    """The benchmark's default ``--controllers`` with a policy: the candidates of its information
    that the preset can build (``available``: ids whose tuned gains exist), then ``design2``.
    """
    return [c for c in candidate_rows(preview) if c == "design1" or c in available] + ["design2"]


def strongest_row(rows: Sequence[Mapping[str, Any]], candidates: Sequence[str]) -> str | None:
    """The candidate with the lowest mean over scenarios of ``rms_mean`` (None if none ran).

    ``rows``: the benchmark's rows (``scenario``, ``controller``, ``rms_mean``).  Only
    candidates present on every scenario of the run compete (a partial row would be compared
    on fewer scenarios); ties go to the earlier candidate.
    """
    by: dict[str, dict[str, float]] = {}
    scen: list[str] = []
    for r in rows:
        by.setdefault(r["controller"], {})[r["scenario"]] = float(r["rms_mean"])
        if r["scenario"] not in scen:
            scen.append(r["scenario"])
    best, best_v = None, float("inf")
    for c in candidates:
        got = by.get(c, {})
        if not scen or any(s not in got for s in scen):
            continue
        v = sum(got[s] for s in scen) / len(scen)
        if v < best_v:
            best, best_v = c, v
    return best
