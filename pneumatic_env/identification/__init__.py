"""From a rig's logs to its simulation: identification of the plant's uncertain parameters.

``pneumatic-force hardware excite`` (:mod:`pneumatic_env.hardware.excite`) records the logs;
``pneumatic-force identify`` (:mod:`.cli`) fits them:

* :mod:`.logs`: reading and checking the log folder (bad logs are refused, naming the problem);
* :mod:`.replays`: the batched, jitted replays of the logged commands through the kernel;
* :mod:`.fit`: the staged least-squares fit, intervals, identifiability warnings, validation;
* :mod:`.outputs`: the identified preset, ``identification.json``, ``report.md``, figures.

Imports only pneumatic_env, numpy, scipy, numba (and matplotlib/tqdm for figures and progress).
"""

from .fit import DEFAULT_FIT, FitResult, FitSpec, identify_logs
from .logs import LogError, LogSet, load_logs

__all__ = ["DEFAULT_FIT", "FitResult", "FitSpec", "LogError", "LogSet", "identify_logs", "load_logs"]
