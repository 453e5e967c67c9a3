"""The distillation's cheaper stages (agents.distill, agents.anticipation) give the same numbers.

Guards: the anticipation teacher with its incremental jump scan gives exactly the full scan's
actions along driven episodes (jumps on the sampling grid included, where a scan on a grid of
its own would place them a sample off); the fit's ``passes`` draws ``epochs`` times that many
samples from all the data, and without it is the old schedule (``epochs`` epochs of the whole
data, one permutation per epoch) bit for bit; a bad ``fit_passes`` is refused.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from agents.anticipation import N_SCAN
from agents.config import env_kwargs_of, load_train_config
from agents.distill import DistillSettings, _Student, fit, teacher_action
from pneumatic_env import kernel as K
from pneumatic_env.exceptions import ConfigError
from pneumatic_env.residual import ResidualForceVectorEnv


def test_scanned_anticipation_teacher_gives_the_full_scans_actions() -> None:
    kw = env_kwargs_of(load_train_config("residual_anticipate"))
    n = 32
    venv = ResidualForceVectorEnv(num_envs=n, max_episode_steps=None, **kw)
    rng = np.random.default_rng(3)
    pushes = on_grid = 0
    for episode in range(2):
        venv.reset(seed=[100 + i for i in range(n)] if episode == 0 else None)
        scan = np.zeros((n, N_SCAN))
        for _ in range(250):
            full = teacher_action(venv, "anticipate")
            fast = teacher_action(venv, "anticipate", scan)
            np.testing.assert_array_equal(fast, full)
            pushes += int(np.count_nonzero(full))
            # a step reference whose jump time is a multiple of the scan's sample spacing
            on_grid += int(np.count_nonzero(full[(venv._r[:, 0] == 3) & (venv._s[:, K.S_T] < 0.1)]))
            act = np.clip(full + 0.3 * rng.standard_normal(n), -1.0, 1.0)  # the student's errors
            venv.step(act.astype(np.float32)[:, None])
    venv.close()
    assert pushes > 100 and on_grid > 0  # the episodes hold pushes, some before grid-aligned steps


def _data(n: int = 600, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    r = np.random.default_rng(seed)
    x = r.standard_normal((n, 6)).astype(np.float32)
    return x, np.tanh(x[:, 0] - 0.5 * x[:, 1]).astype(np.float32) * 0.8


def _old_fit(student: _Student, x: np.ndarray, y: np.ndarray, epochs: int, bs: int, lr: float,
             rng: np.random.Generator) -> float:
    """The schedule before ``passes``: ``epochs`` epochs over all of (x, y), one permutation each."""
    student.mean, student.var = x.mean(axis=0).astype(np.float64), x.var(axis=0).astype(np.float64)
    xn = torch.from_numpy(student.normalise(x))
    yt = torch.from_numpy(y)[:, None]
    opt = torch.optim.Adam(student.net.parameters(), lr=lr)
    sched = torch.optim.lr_scheduler.CosineAnnealingLR(opt, T_max=epochs * math.ceil(len(y) / bs))
    for _ in range(epochs):
        perm = torch.from_numpy(rng.permutation(len(y)))
        tot = 0.0
        for i in range(0, len(y), bs):
            idx = perm[i:i + bs]
            loss = torch.mean((torch.clamp(student.net(xn[idx]), -1.0, 1.0) - yt[idx]) ** 2)
            opt.zero_grad()
            loss.backward()
            opt.step()
            sched.step()
            tot += float(loss.detach()) * len(idx)
    return tot / len(y)


def test_fit_without_passes_is_the_old_schedule_bit_for_bit() -> None:
    x, y = _data()
    a, b = _Student(6, [16], "tanh", 1), _Student(6, [16], "tanh", 1)
    la = fit(a, x, y, 3, 64, 1e-2, np.random.default_rng(5))
    lb = _old_fit(b, x, y, 3, 64, 1e-2, np.random.default_rng(5))
    assert la == lb
    for pa, pb in zip(a.net.parameters(), b.net.parameters(), strict=True):
        assert torch.equal(pa, pb)


def test_fit_passes_draws_epochs_times_that_many_samples_from_all_the_data() -> None:
    x, y = _data()
    s = _Student(6, [16], "tanh", 1)
    seen: list[torch.Tensor] = []
    s.net.register_forward_hook(lambda _m, inp, _out: seen.append(inp[0].detach().clone()))
    loss = fit(s, x, y, 4, 64, 1e-2, np.random.default_rng(5), passes=100)
    assert len(seen) == 4 * math.ceil(100 / 64)  # 8 minibatches, not 4 epochs of 10
    rows = torch.cat(seen)
    xn = torch.from_numpy(s.normalise(x))
    # drawn without replacement from one permutation of all 600 rows (not only the first 100)
    hit = torch.cdist(rows, xn).argmin(dim=1)
    assert len(set(hit.tolist())) == len(hit) and int(hit.max()) >= 100
    assert math.isfinite(loss) and loss > 0


def test_bad_fit_passes_is_refused() -> None:
    with pytest.raises(ConfigError, match="fit_passes"):
        DistillSettings(fit_passes="half")
