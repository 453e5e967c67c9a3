"""Robust pole-clustering (D-stability) synthesis of the force-loop gains by LMIs.

Paper Sec. 5 (eqs. 19-27) and ``docs/model.md`` sec. 11.  The linear part of the force error
dynamics is the double integrator ``X' = (A - b B K) X`` with ``X = (int F~ dt, F~)`` in
``(N s, N)``, ``A = [[0, 1], [0, 0]]``, ``B = [0, 1]^T`` and an uncertain scalar input gain
``b`` in a known interval:

* Design 1 (feedback linearisation + PI + nonlinear damping): ``b = beta~ = beta / beta_n``
  (dimensionless, Table 2 gives ``[0.1068, 1.8933]``) and ``K = [k_1, k_2]`` in
  ``(1/s^2, 1/s)``, ``v_1 = F'_d - K X``.
* Design 2 (pure linear PI, volume variation neglected): ``b = beta h(P_l, P_r, x, sgn u)``
  in N/(s m) and ``K = [K_i, K_p]`` in ``(m/(N s), m/N)``, ``u = -K_p F~ - K_i int F~ dt``.

The D-region is the strip ``lambda_min <= Re s <= lambda_max`` intersected with the sector
``|Im s| <= tan(theta) (-Re s)`` (damping ratio >= cos theta).  The LMIs are written in
``P = P^T > 0`` and ``W = K P`` (Chilali-Gahinet), imposed at both vertices of the gain
interval (they are affine in ``b``, so the whole interval is covered by one common ``P``), and
every answer is re-checked with numpy eigenvalues on a dense grid of ``b``.

Two facts found with this module (see :func:`run_synthesize`):

* The paper's Design 1 gain ``K = [177.8, 74.9]`` has its fast pole at about -139.4 rad/s at
  ``beta~_max = 1.8933``, outside ``lambda_min = -120``: it is not D-stable over the full
  Table 2 range, so its margin is negative.
* Any ``K`` that keeps both poles in the strip for every ``b`` in ``[b_min, b_max]`` needs
  ``b_max / b_min <= lambda_min / lambda_max`` (the pole sum is ``-b k_2``; both real parts
  lie in the strip).  With a common ``P`` the LMIs of the paper region are feasible up to a
  ratio of about 30.5 (:func:`max_uncertainty_ratio`).  The Design 2 envelope of Table 2
  (``beta`` in [0.075, 1.3297], full stroke, ``|F| <= 110`` N) has a ratio of about 200, so
  Design 2 on the paper region is infeasible for *any* PI gain; :func:`design2_envelope`
  takes narrower ``beta_range`` / ``position_range`` arguments to get a feasible design.

The package, one job per module:

* :mod:`~baselines.lmi.region`: the D-region, closed-loop poles and margins, Table 2's
  uncertainty and the paper's gains (numpy only);
* :mod:`~baselines.lmi.envelope`: Design 2's input-gain envelope, from the kernel's own
  :func:`pneumatic_env.kernel.force_h`;
* :mod:`~baselines.lmi.synthesis`: the LMIs (cvxpy), their solution and eigenvalue re-check;
* :mod:`~baselines.lmi.plot`: the D-region figure (matplotlib);
* :mod:`~baselines.lmi.report`: :func:`compare_design2` and :func:`run_synthesize`, what ``pneumatic-force synthesize``
  prints and writes (its command line: :mod:`baselines.synthesize_cli`).

Every public name is importable from ``baselines.lmi`` itself.
"""

from __future__ import annotations

from baselines.lmi import envelope, plot, region, report, synthesis
from baselines.lmi.envelope import *  # noqa: F403
from baselines.lmi.plot import *  # noqa: F403
from baselines.lmi.region import *  # noqa: F403
from baselines.lmi.report import *  # noqa: F403
from baselines.lmi.synthesis import *  # noqa: F403

#: every public name of the five modules: each module's own ``__all__``
__all__ = [*region.__all__, *synthesis.__all__, *report.__all__, *envelope.__all__, *plot.__all__]
