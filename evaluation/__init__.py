"""The evaluation of every controller and policy, on the top floor above the other packages.

* :mod:`evaluation.benchmark`: the paper benchmark (``pneumatic-force benchmark``);
* :mod:`evaluation.scenarios`: the paper and robustness scenario suites;
* :mod:`evaluation.verdict`: the acceptance rules of a policy against the classical rows;
* :mod:`evaluation.tuning`: the search that writes the tuned gains (``pneumatic-force tune``);
* :mod:`evaluation.freqresp`, :mod:`evaluation.step_response`: frequency and step responses;
* :mod:`evaluation.position_benchmark`: the position task's benchmark.
"""

from __future__ import annotations
