"""The one batch loop over the closed loop's row step (``closed_loop.step_rows``).

* its options agree with each other: the statistics folded in on the fly equal those of the
  logged trace, rows sharing a noise block equal rows with their own copy of it, the serial
  and parallel loops give the same floats;
* no other jitted function of the project loops over ``step_row`` (the privileged MPC teacher's
  look-ahead rollouts excepted, a different job).
"""

from __future__ import annotations

import ast
from pathlib import Path

import numpy as np

from pneumatic_env import closed_loop as CL
from pneumatic_env import kernel as K
from pneumatic_env.config import EnvConfig
from pneumatic_env.controllers.design1 import Design1
from pneumatic_env.controllers.design2 import Design2
from pneumatic_env.params import PlantParams
from pneumatic_env.references import Reference

ROOT = Path(__file__).resolve().parents[1]
#: modules whose jitted functions may call a row step: the two loops' own modules, and the
#: MPC teacher (many short look-ahead rollouts per row, restored between candidates)
ALLOWED = {"pneumatic_env/closed_loop.py", "pneumatic_env/position_loop.py", "agents/mpc.py"}


def _rows(m: int, seed: int = 0):
    """m rows on two plants (rows 2k and 2k+1 share plant k's noise), Design 1 and Design 2."""
    rng = np.random.default_rng(seed)
    plants = [PlantParams(mass=float(rng.uniform(0.2, 0.6))) for _ in range(m // 2)]
    ctrls = [Design1(), Design2()]
    P = np.stack([plants[i // 2].to_array() for i in range(m)])
    R = np.tile(Reference("sine", 90.0, 3.0).to_array(), (m, 1))
    arrs = [ctrls[i % 2].arrays() for i in range(m)]
    PN = np.stack([a[0] for a in arrs])
    C = np.stack([a[1] for a in arrs])
    CFG = np.stack([CL.loop_config(EnvConfig(), int(ctrls[i % 2].kind), base_obs=False) for i in range(m)])
    return P, R, PN, C, CFG


def _run(m: int, n: int, shared: bool, serial: bool = False):
    P, R, PN, C, CFG = _rows(m)
    noise = np.random.default_rng(3).standard_normal((m // 2, n + 1, 3))
    NOISE = noise if shared else noise[np.arange(m) // 2].copy()
    NIDX = (np.arange(m) // 2).astype(np.int64) if shared else CL.NO_I
    S, CS = np.zeros((m, CL.N_ROW)), np.zeros((m, CL.N_CSTATE))
    OBS = np.zeros((m, 16), dtype=np.float32)
    for i in range(m):
        CL.reset_row(S[i], P[i], R[i], NOISE[i // 2 if shared else i, 0], CS[i])
    CFG[:, CL.G_K0] = 1
    CFG[:, CL.G_N] = n // 2
    LOG = np.zeros((m, n, CL.N_LOG))
    ACC = np.zeros((m, CL.N_ACC))
    loop = CL.step_rows_serial if serial else CL.step_rows
    for j0 in (0, n // 2):  # two calls of n/2 control periods each
        loop(S, P, R, NOISE, NIDX, np.zeros((m, 1)), PN, C, CS, CFG, OBS, CL.NO_F, LOG, CL.NO_I, j0, ACC, 100,
             CL.NO_B, CL.NO_F, CL.NO_F, CL.NO_I, CL.NO_F, CL.NO_B, CL.NO_B, CL.NO_INFO, CL.NO_OBS)
    return S, LOG, ACC, P


def test_statistics_on_the_fly_equal_those_of_the_logged_trace() -> None:
    S, LOG, ACC, P = _run(4, 400, shared=True)
    assert np.all(np.isfinite(S)) and np.ptp(LOG[0, :, 1]) > 10.0  # the rows moved
    for i in range(4):
        acc = np.zeros(CL.N_ACC)
        CL.accumulate(np.ascontiguousarray(LOG[i]), LOG.shape[1], 0, 100, P[i, K.P_UMAX], acc)
        np.testing.assert_array_equal(acc, ACC[i])
    e = LOG[:, 99:, 1] - LOG[:, 99:, 2]  # samples 100 .. n (sample k is log row k - 1)
    np.testing.assert_array_equal(ACC[:, 2], e.shape[1])
    np.testing.assert_array_equal(ACC[:, 0], np.abs(e).max(axis=1))


def test_shared_noise_rows_equal_own_copies_and_serial_equals_parallel() -> None:
    a = _run(4, 200, shared=True)
    b = _run(4, 200, shared=False)
    c = _run(4, 200, shared=True, serial=True)
    for x, y, z in zip(a[:3], b[:3], c[:3], strict=True):
        np.testing.assert_array_equal(x, y)
        np.testing.assert_array_equal(x, z)
    assert not np.array_equal(a[1][0], a[1][1])  # Design 1 and Design 2 differ on one plant


def _njit_functions(tree: ast.AST):
    for node in ast.walk(tree):
        if isinstance(node, ast.FunctionDef):
            for d in node.decorator_list:
                f = d.func if isinstance(d, ast.Call) else d
                if (isinstance(f, ast.Name) and f.id == "njit") or (isinstance(f, ast.Attribute) and f.attr == "njit"):
                    yield node


def test_no_other_jitted_loop_over_the_row_step() -> None:
    """Only the one batch loops (and the MPC teacher) call a row step from jitted code."""
    found = []
    for pkg in ("pneumatic_env", "baselines", "agents", "evaluation"):
        for path in sorted((ROOT / pkg).rglob("*.py")):
            rel = path.relative_to(ROOT).as_posix()
            if rel in ALLOWED:
                continue
            for fn in _njit_functions(ast.parse(path.read_text(encoding="utf-8"))):
                for call in ast.walk(fn):
                    if isinstance(call, ast.Call):
                        f = call.func
                        name = f.attr if isinstance(f, ast.Attribute) else getattr(f, "id", "")
                        if name in ("step_row", "step_row_checked"):
                            found.append(f"{rel}:{call.lineno} ({fn.name})")
    assert not found, "jitted loops over step_row outside the one batch loop: " + ", ".join(found)
