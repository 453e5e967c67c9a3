"""Gain synthesis and LTI analysis of the paper's controllers.

* :mod:`baselines.lmi`: D-region pole-clustering synthesis of Design 2's gains with cvxpy;
* :mod:`baselines.linear_control`: the controllers and the linearized plant as LTI objects
  (python-control): closed-loop transfer functions, margins;
* :mod:`baselines.synthesize_cli`: ``pneumatic-force synthesize``.

The controllers themselves live beside their laws in :mod:`pneumatic_env.controllers`.
"""

from __future__ import annotations
