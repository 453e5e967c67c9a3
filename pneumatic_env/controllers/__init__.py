"""The classical controllers beside their control laws (:mod:`pneumatic_env.laws`).

* :mod:`~pneumatic_env.controllers.design1`, :mod:`~pneumatic_env.controllers.design2`: the
  paper's Design 1 and Design 2 as parameter objects (``arrays()`` gives the loop's arrays);
* :mod:`~pneumatic_env.controllers.nominal`: the controllers' nominal model of a preset;
* :mod:`~pneumatic_env.controllers.tuned`: the tuned-gains files (``configs/tuned/``);
* :mod:`~pneumatic_env.controllers.factory`: the one controller factory ``make_controller``;
* :mod:`~pneumatic_env.controllers.cascade`: the position task's cascade over Design 1.
"""

from __future__ import annotations
