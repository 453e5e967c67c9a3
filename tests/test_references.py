"""Force references: exact derivatives, amplitudes, shapes, and the preview in the observation."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import pneumatic_env  # noqa: F401  (registers the ids)
from pneumatic_env.config import ReferenceSpec
from pneumatic_env.env import sample_reference
from pneumatic_env.exceptions import ConfigError
from pneumatic_env.references import N_COMP_MAX, REF_KINDS, Reference, random_reference, ref_eval

H = 1e-6  # finite-difference half step [s]


def fd_check(ref: Reference, ts: np.ndarray, skip: np.ndarray | None = None) -> None:
    """Central difference of F_d against the returned dF_d/dt at times ``ts`` [s]."""
    r = ref.to_array()
    scale = max(abs(ref.amplitude) * 2 * math.pi * max(ref.frequency, ref.f1, 0.1), 1.0)  # N/s
    for k, t in enumerate(ts):
        if skip is not None and skip[k]:
            continue
        fp, _ = ref_eval(r, t + H)
        fm, _ = ref_eval(r, t - H)
        _, d = ref_eval(r, t)
        fd = (fp - fm) / (2 * H)
        assert d == pytest.approx(fd, abs=1e-5 * scale), f"{ref.kind} at t={t}"


def near(ts: np.ndarray, events: np.ndarray, tol: float = 3 * H) -> np.ndarray:
    """Mark the ``ts`` that lie within ``tol`` of any event time."""
    if len(events) == 0:
        return np.zeros(len(ts), bool)
    return np.min(np.abs(ts[:, None] - events[None, :]), axis=1) < tol


_amp = st.floats(1.0, 200.0)
_freq = st.floats(0.1, 5.0)
_off = st.floats(-100.0, 100.0)
_phase = st.floats(-math.pi, math.pi)
_times = st.lists(st.floats(H * 4, 5.0), min_size=5, max_size=30).map(np.array)


# ---------------------------------------------------------------------------------------
# derivatives


@settings(max_examples=60, deadline=None)
@given(a=_amp, f=_freq, off=_off, ph=_phase, ts=_times)
def test_sine_derivative(a: float, f: float, off: float, ph: float, ts: np.ndarray) -> None:
    fd_check(Reference("sine", a, f, off, ph), ts)


@settings(max_examples=60, deadline=None)
@given(a=_amp, f=_freq, off=_off, ph=_phase, ts=_times)
def test_triangle_derivative(a: float, f: float, off: float, ph: float, ts: np.ndarray) -> None:
    # corners at f t + ph / 2 pi + 1/4 = k / 2 (slope changes sign there)
    k = np.arange(-2, 2 * 5.0 * f + 4)
    corners = (k / 2 - 0.25 - ph / (2 * math.pi)) / f
    fd_check(Reference("triangle", a, f, off, ph), ts, near(ts, corners))


@settings(max_examples=60, deadline=None)
@given(a=_amp, f=_freq, off=_off, ph=_phase, ts=_times)
def test_tooth_derivative_except_at_the_drop(a: float, f: float, off: float, ph: float,
                                             ts: np.ndarray) -> None:
    # the drop: f t + ph / 2 pi + 1/2 = k
    k = np.arange(-2, 5.0 * f + 4)
    drops = (k - 0.5 - ph / (2 * math.pi)) / f
    fd_check(Reference("tooth", a, f, off, ph), ts, near(ts, drops))


@settings(max_examples=40, deadline=None)
@given(a=_amp, t_step=st.floats(0.0, 2.0), ts=_times)
def test_step_derivative(a: float, t_step: float, ts: np.ndarray) -> None:
    fd_check(Reference("step", a, t_step=t_step), ts, near(ts, np.array([t_step])))


@settings(max_examples=60, deadline=None)
@given(a=_amp, f=_freq, f1=st.floats(0.0, 8.0), dur=st.floats(0.2, 4.0), off=_off, ts=_times)
def test_chirp_derivative(a: float, f: float, f1: float, dur: float, off: float, ts: np.ndarray) -> None:
    """Smooth through the end of the sweep at t = duration (held at f1 afterwards)."""
    ref = Reference("chirp", a, f, off, f1=f1, duration=dur)
    fd_check(ref, np.concatenate([ts, [dur, dur - 1e-4, dur + 1e-4]]))


@settings(max_examples=40, deadline=None)
@given(a=_amp, fmax=st.floats(0.5, 10.0), n=st.integers(1, N_COMP_MAX), seed=st.integers(0, 2**32 - 1),
       off=_off, ts=_times)
def test_random_derivative(a: float, fmax: float, n: int, seed: int, off: float, ts: np.ndarray) -> None:
    ref = random_reference(np.random.default_rng(seed), a, fmax, n, off)
    r = ref.to_array()
    scale = a * 2 * math.pi * fmax  # bound on |dF_d/dt|: sum |a_k| 2 pi f_k <= A 2 pi f_max
    for t in ts:
        fd = (ref_eval(r, t + H)[0] - ref_eval(r, t - H)[0]) / (2 * H)
        assert ref_eval(r, t)[1] == pytest.approx(fd, abs=1e-5 * scale)


# ---------------------------------------------------------------------------------------
# amplitude and shape


@pytest.mark.parametrize("kind", ["sine", "triangle", "tooth"])
@pytest.mark.parametrize("a,f,off,ph", [(90.0, 1.0, 0.0, 0.0), (75.0, 2.5, 20.0, 1.0), (5.0, 0.3, -40.0, -2.0)])
def test_periodic_amplitude_reached_and_respected(kind: str, a: float, f: float, off: float, ph: float) -> None:
    ref = Reference(kind, a, f, off, ph)
    t = np.linspace(0.0, 2.0 / f, 20001)
    v, _ = ref(t)
    assert np.max(np.abs(v - off)) <= a * (1 + 1e-12)
    assert v.max() - off >= 0.999 * a and off - v.min() >= 0.999 * a
    # mean over whole periods is the offset (a zero-mean shape)
    assert np.mean(v[:-1]) == pytest.approx(off, abs=2e-3 * a)


@pytest.mark.parametrize("kind", ["sine", "triangle", "tooth"])
def test_periodic_references_start_at_offset_rising(kind: str) -> None:
    v, d = Reference(kind, 90.0, 1.0, 10.0)(0.0)
    assert v[0] == pytest.approx(10.0, abs=1e-9) and d[0] > 0


def test_triangle_and_tooth_known_values() -> None:
    """Hand values at f = 2 Hz, A = 50 N: slopes 4 A f = 400 N/s and 2 A f = 200 N/s."""
    tri = Reference("triangle", 50.0, 2.0)
    v, d = tri(np.array([0.0, 0.125, 0.25, 0.375, 0.0625, 0.1875]))
    np.testing.assert_allclose(v, [0.0, 50.0, 0.0, -50.0, 25.0, 25.0], atol=1e-9)
    np.testing.assert_allclose(d[[0, 4]], [400.0, 400.0])
    np.testing.assert_allclose(d[5], -400.0)
    tooth = Reference("tooth", 50.0, 2.0)
    drop = 0.25  # (1 - 1/2) / f
    v, d = tooth(np.array([0.0, 0.125, drop - 1e-9, drop + 1e-9]))
    np.testing.assert_allclose(v, [0.0, 25.0, 50.0, -50.0], atol=1e-6)
    np.testing.assert_allclose(d, 200.0)


def test_square_known_values() -> None:
    """f = 2 Hz, A = 30 N, offset 10 N: +A for the first half period, a 2 A drop at t = 0.25 s,
    a 2 A rise at t = 0.5 s; derivative 0; the phase shifts it like a sine's.
    """
    sq = Reference("square", 30.0, 2.0, 10.0)
    v, d = sq(np.array([0.0, 0.1, 0.25 - 1e-9, 0.25 + 1e-9, 0.4, 0.5 + 1e-9, 0.7]))
    np.testing.assert_allclose(v, [40.0, 40.0, 40.0, -20.0, -20.0, 40.0, 40.0], atol=1e-9)
    np.testing.assert_array_equal(d, 0.0)
    shifted = Reference("square", 30.0, 2.0, 10.0, phase=math.pi / 2)   # sgn(cos): drop at 0.125 s
    v, _ = shifted(np.array([0.12, 0.13]))
    np.testing.assert_allclose(v, [40.0, -20.0], atol=1e-9)
    # mean over a period is the offset
    t = np.linspace(0.0, 0.5, 50001)[:-1]
    assert np.mean(sq(t)[0]) == pytest.approx(10.0, abs=0.01)


def test_step_values() -> None:
    v, d = Reference("step", 40.0, offset=5.0, t_step=0.1)(np.array([0.0, 0.0999, 0.1, 1.0]))
    np.testing.assert_array_equal(v, [5.0, 5.0, 45.0, 45.0])
    np.testing.assert_array_equal(d, 0.0)


def test_chirp_instantaneous_frequency() -> None:
    """Linear sweep 1 -> 3 Hz over 2 s: zero crossings get denser, amplitude kept."""
    ref = Reference("chirp", 60.0, 1.0, f1=3.0, duration=2.0)
    t = np.linspace(0, 3, 300001)
    v, d = ref(t)
    assert np.max(np.abs(v)) <= 60.0 * (1 + 1e-12) and np.max(np.abs(v)) > 59.9
    # peak |dF/dt| after the sweep is A 2 pi f1
    assert np.max(np.abs(d[t > 2.0])) == pytest.approx(60.0 * 2 * math.pi * 3.0, rel=1e-4)
    zc = t[1:][np.diff(np.sign(v)) != 0]
    assert np.sum(zc < 1.0) < np.sum((zc >= 2.0) & (zc < 3.0))
    assert np.sum((zc >= 2.0) & (zc < 3.0)) == 6  # 3 Hz: two crossings per period


@settings(max_examples=50, deadline=None)
@given(a=_amp, fmax=st.floats(0.5, 10.0), n=st.integers(1, N_COMP_MAX), seed=st.integers(0, 2**32 - 1),
       off=_off)
def test_random_reference_bounded_by_amplitude(a: float, fmax: float, n: int, seed: int, off: float) -> None:
    ref = random_reference(np.random.default_rng(seed), a, fmax, n, off)
    amps = np.array([c[0] for c in ref.components])
    freqs = np.array([c[1] for c in ref.components])
    assert len(ref.components) == n
    assert amps.sum() == pytest.approx(a, rel=1e-12) and np.all(amps > 0)
    assert np.all((freqs >= 0.1) & (freqs <= fmax))
    v, _ = ref(np.linspace(0, 10, 2001))
    assert np.all(np.abs(v - off) <= a * (1 + 1e-12))


def test_random_reference_reproducible() -> None:
    r1 = random_reference(np.random.default_rng(3), 80.0)
    r2 = random_reference(np.random.default_rng(3), 80.0)
    assert r1 == r2


def test_sample_reference_from_spec() -> None:
    spec = ReferenceSpec(kinds=("sine", "tooth", "random"), amplitude=(60.0, 100.0),
                         frequency=(0.5, 3.0), offset=(-10.0, 10.0), random_phase=True)
    rng = np.random.default_rng(0)
    seen = set()
    for _ in range(60):
        ref = sample_reference(spec, rng)
        seen.add(ref.kind)
        assert 60.0 <= ref.amplitude <= 100.0 and -10.0 <= ref.offset <= 10.0
        if ref.kind != "random":
            assert 0.5 <= ref.frequency <= 3.0 and -math.pi <= ref.phase <= math.pi
    assert seen == {"sine", "tooth", "random"}


@pytest.mark.parametrize("kw,match", [
    ({"kind": "pulse"}, "pulse"),
    ({"amplitude": math.nan}, "amplitude"),
    ({"frequency": -1.0}, "frequenc"),
    ({"duration": 0.0}, "duration"),
    ({"phase": "0"}, "phase"),
    ({"components": ((1.0, 1.0, 0.0),) * (N_COMP_MAX + 1)}, "components"),
])
def test_reference_validation(kw: dict, match: str) -> None:
    with pytest.raises(ConfigError, match=match):
        Reference(**kw)


def test_every_kind_is_tested() -> None:
    assert set(REF_KINDS) == {"sine", "triangle", "tooth", "step", "chirp", "random", "square"}


# ---------------------------------------------------------------------------------------
# preview in the observation


@pytest.mark.parametrize("kind", ["sine", "tooth", "chirp"])
def test_preview_entries_equal_future_reference_values(kind: str) -> None:
    """obs[10 + k] = F_d(t + (k + 1) preview_dt) / force_scale, and the env later sees that value."""
    n_prev, dt_prev = 5, 2e-3  # 20 control periods apart
    env = gym.make("PneumaticForce-v0", preview_steps=n_prev, preview_dt=dt_prev)
    ref = Reference(kind, 80.0, 2.0, 5.0, 0.3, f1=4.0, duration=1.0)
    obs, info = env.reset(seed=0, options={"reference": ref})
    fs = env.unwrapped.config.force_scale
    history = [(info["time"], obs)]
    for _ in range(200):
        obs, _, _, _, info = env.step(np.array([0.2], np.float32))
        history.append((info["time"], obs))
    for t, o in history[::7]:
        want, _ = ref(t + dt_prev * np.arange(1, n_prev + 1))
        np.testing.assert_allclose(o[10:10 + n_prev] * fs, want, rtol=1e-6, atol=1e-4)
    # what was previewed k + 1 steps of 20 periods ahead is what the reference entry shows then
    for i in range(0, 100, 9):
        _, o_now = history[i]
        for k in range(n_prev):
            _, o_later = history[i + 20 * (k + 1)]
            assert o_now[10 + k] == pytest.approx(o_later[1], rel=1e-5, abs=1e-6)


def test_reference_entries_of_the_observation() -> None:
    """obs[1] = F_d(t) / 250 N and obs[2] = dF_d/dt(t) / 2000 N/s at the step's end time."""
    env = gym.make("PneumaticForce-v0")
    env.reset(seed=0)
    ref = env.unwrapped.reference
    for _ in range(37):
        obs, _, _, _, info = env.step(np.zeros(1, np.float32))
    v, d = ref(info["time"])
    assert obs[1] == pytest.approx(v[0] / 250.0, rel=1e-6)
    assert obs[2] == pytest.approx(d[0] / 2000.0, rel=1e-6)
    assert info["force_ref"] == pytest.approx(v[0], rel=1e-12)
    assert info["force_ref_rate"] == pytest.approx(d[0], rel=1e-12)


# ---------------------------------------------------------------------------------------
# the next jump ahead (references.next_jump, env.jump_preview)


def test_next_jump_finds_size_and_time_of_a_step_a_drop_and_nothing_on_a_sine() -> None:
    from pneumatic_env.references import JUMP_DT, next_jump

    step = Reference("step", 60.0, offset=-30.0, t_step=0.5).to_array()
    j, tj, dfd = next_jump(step, 0.47, 0.04)
    assert j == pytest.approx(60.0) and tj == pytest.approx(0.03, abs=JUMP_DT) and dfd == 0.0
    assert next_jump(step, 0.45, 0.04) == (0.0, 0.04, 0.0)            # beyond the horizon
    assert next_jump(step, 0.51, 0.04)[0] == 0.0                       # already past
    assert next_jump(step, 0.47, 0.04, 60.0)[0] == 0.0                 # jmin: only larger jumps count
    assert next_jump(step, 0.47, 0.04, 59.0)[0] == pytest.approx(60.0)
    tooth = Reference("tooth", 50.0, 2.0).to_array()                   # drop of 100 N at t = 0.25 s
    j, tj, dfd = next_jump(tooth, 0.24, 0.02)
    assert j == pytest.approx(-100.0, abs=0.05) and tj == pytest.approx(0.01, abs=JUMP_DT) and dfd == 200.0
    square = Reference("square", 30.0, 2.0).to_array()                 # rises by 60 N at t = 0.5 s
    assert next_jump(square, 0.49, 0.02)[0] == pytest.approx(60.0)
    sine = Reference("sine", 150.0, 5.0).to_array()                    # the fastest smooth reference: no jump
    assert all(next_jump(sine, t, 0.2)[0] == 0.0 for t in np.linspace(0, 0.2, 21))


def test_jump_preview_entries_of_the_observation() -> None:
    """env.jump_preview = 0.04 s: the last two entries are J / force_scale and t_j / 0.04 of
    the next jump seen from the env's time, (0, 1) without one.
    """
    env = gym.make("PneumaticForce-v0", jump_preview=0.04)
    assert env.unwrapped.observation_names[-2:] == ("next_jump", "next_jump_time")
    obs, info = env.reset(seed=0, options={"reference": Reference("step", 60.0, offset=-30.0, t_step=0.1)})
    seen = []
    for _ in range(120):
        obs, _, _, _, info = env.step(np.zeros(1, np.float32))
        seen.append((info["time"], obs[-2], obs[-1]))
    for t, j, tn in seen:
        if 0.1 - 0.04 + 2e-4 < t < 0.1 - 2e-4:
            assert j == pytest.approx(60.0 / 250.0) and tn == pytest.approx((0.1 - t) / 0.04, abs=0.01)
        elif t < 0.1 - 0.04 - 2e-4 or t > 0.1 + 2e-4:
            assert j == 0.0 and tn == 1.0
    env.close()
