"""Open-loop replay of a logged spool-command sequence through the plant model.

This is how you validate the model against rig logs: take the valve command your controller
sent on the rig (and, if you have it, the external load force), feed it to the model open
loop, and compare the simulated pressures, force and position with the measured ones::

    pneumatic-force simulate --config paper_rig --input commands.csv --output states.csv

Input CSV (``--input``)
-----------------------
Comma-separated, one header line, then one row per sample; lines starting with ``#`` and
blank lines are skipped; extra columns (say, your measured pressures) are ignored.

==================  =====  ==================================================================
column              unit   meaning
==================  =====  ==================================================================
``t_s``             s      sample time, strictly increasing, on the control-period grid
                           (``plant.control_period``, 100 us by default) to within 5 % of a
                           period; the first row is the start of the replay (model time 0)
``u_V``             V      valve command voltage, 0..10 V, 5 V = spool centred, 10 V =
                           +u_max (left chamber to supply)  -- or --
``u_m``             m      spool command in metres, -u_max..+u_max (give exactly one of
                           ``u_V`` / ``u_m``)
``load_force_N``    N      optional: external load force on the piston, positive pushing
                           towards x = 0 (opposing positive motion); sets ``load_mode``
                           'force' (the config's mode must be 'free' or 'force')
==================  =====  ==================================================================

Row k's command (and load force) is held from ``t_k`` until ``t_{k+1}``, i.e. for
``(t_{k+1} - t_k) / control_period`` control periods (zero-order hold, as the DAQ does); the
last row's command is reported but not applied (its interval is unknown).  A command outside
the valve's range is clipped to it with a warning and flagged in ``command_clipped``
(``--strict`` refuses it instead): a rig log often carries a few millivolts beyond 10 V, and
the spool cannot go further anyway.  Everything else that is wrong (missing column, text or
NaN/inf in a number, time not increasing or off the grid, fewer than two rows) is refused
with a :class:`ReplayInputError` naming the line and column.

Output CSV (``--output``)
-------------------------
One row per input row, the state *at* ``t_k`` (before row k's command acts), written to a
temporary file next to the target and renamed over it only when complete, so an existing
file is never left half-written.  Columns (:data:`OUTPUT_COLUMNS`), SI units:

=========================  =======  ==========================================================
column                     unit     meaning
=========================  =======  ==========================================================
``t_s``                    s        input time
``spool_command_m``        m        command applied from t_k (after clipping)
``spool_command_V``        V        the same as a valve voltage (5 V centred)
``command_clipped``        0/1      1 if the input command was outside the valve range
``load_force_N``           N        external load force on the piston at t_k (load mode)
``x_m``                    m        piston position (0 = left end of the stroke)
``v_m_s``                  m/s      piston velocity
``p_left_Pa``              Pa       left chamber absolute pressure
``p_right_Pa``             Pa       right chamber absolute pressure
``force_N``                N        pneumatic force S_l P_l - S_r P_r
``spool_m``                m        spool position (equals the command for valve_order 0)
``p_left_measured_Pa``     Pa       left pressure sensor (noise if ``--noise``, quantized)
``p_right_measured_Pa``    Pa       right pressure sensor
``x_measured_m``           m        position sensor
``v_filtered_m_s``         m/s      differentiated, filtered position (the rig's velocity)
``force_measured_N``       N        force from the measured pressures
``mdot_left_kg_s``         kg/s     mass flow into the left chamber (negative: out), T = T_a
``mdot_right_kg_s``        kg/s     mass flow into the right chamber
``friction_N``             N        LuGre friction force
``stop_force_N``           N        end-stop force (non-zero only in contact)
``alpha``                  -        alpha(t) of the plant
``beta``                   -        beta(t) of the plant
=========================  =======  ==========================================================

The plant is the config's fixed ``plant:`` block (its ``randomize:`` block is ignored) with
``--set name=value`` overrides; set the initial state with ``--set initial_position=...``,
``--set initial_pressure_left=...`` to match the log's first sample.  Sensor noise is off by
default (``--noise`` turns it on, drawn from ``numpy.random.default_rng(--seed)``).
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import io
import math
import sys
import time
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numba import njit

from . import kernel as K
from .env import make_config
from .exceptions import ConfigError
from .outdir import atomic_write, prepare_output_file
from .params import PlantParams
from .stability import check_log
from .textfile import read_text

__all__ = [
    "OUTPUT_COLUMNS",
    "TIME_COLUMN",
    "VOLT_COLUMN",
    "METRE_COLUMN",
    "LOAD_COLUMN",
    "GRID_TOLERANCE",
    "CommandLog",
    "ReplayInputError",
    "ReplayWarning",
    "read_commands",
    "replay",
    "write_states",
    "parse_overrides",
    "add_arguments",
    "main",
]

TIME_COLUMN = "t_s"
VOLT_COLUMN = "u_V"
METRE_COLUMN = "u_m"
LOAD_COLUMN = "load_force_N"
#: allowed distance of a sample time from the control-period grid [periods]
GRID_TOLERANCE = 0.05
#: valve voltage: 0 V <-> -u_max, 5 V centred, 10 V <-> +u_max
VOLT_CENTRE = 5.0
VOLT_SPAN = 5.0

OUTPUT_COLUMNS: tuple[str, ...] = (
    "t_s", "spool_command_m", "spool_command_V", "command_clipped", "load_force_N",
    "x_m", "v_m_s", "p_left_Pa", "p_right_Pa", "force_N", "spool_m",
    "p_left_measured_Pa", "p_right_measured_Pa", "x_measured_m", "v_filtered_m_s",
    "force_measured_N", "mdot_left_kg_s", "mdot_right_kg_s", "friction_N", "stop_force_N",
    "alpha", "beta",
)
_N_OUT = len(OUTPUT_COLUMNS)
_N_SIM = _N_OUT - 4  # columns computed in the jitted loop (after the 4 input echoes)
_CHUNK = 65536  # rows per jitted block (bounds the noise buffer)


#: the longest replay [s] (rig time): bounds the compute and the noise draws before any allocation
MAX_REPLAY_S = 3600.0

class ReplayInputError(ConfigError):
    """The command CSV cannot be replayed (the message names the line and column).

    A :class:`~pneumatic_env.exceptions.ConfigError` (hence a ``ValueError``) so that the
    ``pneumatic-force`` command line reports it as a clean error.
    """


class ReplayWarning(UserWarning):
    """A command outside the valve range was clipped."""


@dataclass(frozen=True)
class CommandLog:
    """A parsed, checked command log.

    ``t``: sample times [s]; ``u``: spool commands [m], already clipped to +-u_max;
    ``clipped``: which rows were clipped; ``load``: external load force [N] or ``None``;
    ``periods``: control periods from the first row to each row (strictly increasing ints).
    """

    t: np.ndarray
    u: np.ndarray
    clipped: np.ndarray
    load: np.ndarray | None
    periods: np.ndarray
    unit: str  # "V" or "m": the unit of the command column in the file

    @property
    def n_periods(self) -> int:
        """Number of control periods the replay integrates."""
        return int(self.periods[-1])


# ---------------------------------------------------------------------------------------
# reading


def _rows(path: Path) -> tuple[list[str], list[tuple[int, list[str]]]]:
    if not path.exists():
        raise ReplayInputError(f"{path}: no such file")
    try:  # UTF-8 text only: a gzipped, UTF-16 or binary file is named, not a traceback
        text = read_text(path, "command CSV")
    except ConfigError as exc:
        raise ReplayInputError(str(exc)) from exc
    with io.StringIO(text, newline="") as fh:
        header: list[str] | None = None
        body: list[tuple[int, list[str]]] = []
        for lineno, row in enumerate(csv.reader(fh), start=1):
            if not row or not "".join(row).strip() or row[0].lstrip().startswith("#"):
                continue
            if header is None:
                header = [c.strip() for c in row]
                continue
            body.append((lineno, row))
    if header is None:
        raise ReplayInputError(f"{path}: empty file (expected a header line with {TIME_COLUMN}, "
                               f"{VOLT_COLUMN} or {METRE_COLUMN})")
    return header, body


def read_commands(path: str | Path, plant: PlantParams, strict: bool = False) -> CommandLog:
    """Read and check a command CSV (format in the module docstring) for ``plant``.

    ``strict``: refuse commands outside the valve range instead of clipping them (a
    :class:`ReplayWarning` reports clipping).  Raises :class:`ReplayInputError`.
    """
    path = Path(path)
    header, body = _rows(path)
    dup = sorted({c for c in header if header.count(c) > 1})
    if dup:
        raise ReplayInputError(f"{path}: duplicate column(s) {dup}")
    if TIME_COLUMN not in header:
        raise ReplayInputError(f"{path}: missing column {TIME_COLUMN!r} (time [s]); found {header}")
    has_v, has_m = VOLT_COLUMN in header, METRE_COLUMN in header
    if has_v == has_m:
        what = "both" if has_v else "neither"
        raise ReplayInputError(
            f"{path}: needs exactly one command column, {VOLT_COLUMN!r} (valve voltage 0..10 V) "
            f"or {METRE_COLUMN!r} (spool position [m]); found {what} in {header}")
    cmd_col = VOLT_COLUMN if has_v else METRE_COLUMN
    cols = [TIME_COLUMN, cmd_col] + ([LOAD_COLUMN] if LOAD_COLUMN in header else [])
    pos = [header.index(c) for c in cols]
    if len(body) < 2:
        raise ReplayInputError(f"{path}: needs at least two data rows (a start and an end time), "
                               f"found {len(body)}")
    data = np.empty((len(body), len(cols)))
    for i, (lineno, row) in enumerate(body):
        if len(row) != len(header):
            raise ReplayInputError(f"{path}, line {lineno}: {len(row)} fields, the header has {len(header)}")
        for j, (c, k) in enumerate(zip(cols, pos, strict=True)):
            text = row[k].strip()
            try:
                val = float(text)
            except ValueError:
                raise ReplayInputError(f"{path}, line {lineno}, column {c!r}: {text!r} is not a number") from None
            if not math.isfinite(val):
                raise ReplayInputError(f"{path}, line {lineno}, column {c!r}: {text!r} is not finite")
            data[i, j] = val
    lines = np.array([ln for ln, _ in body])
    t = data[:, 0]
    bad = np.flatnonzero(np.diff(t) <= 0)
    if bad.size:
        i = int(bad[0]) + 1
        raise ReplayInputError(
            f"{path}, line {lines[i]}: {TIME_COLUMN}={float(t[i])!r} s does not come after the previous "
            f"row's {float(t[i - 1])!r} s (time must increase strictly)")
    dt = plant.control_period
    k = (t - t[0]) / dt
    periods = np.rint(k).astype(np.int64)
    off = np.abs(k - periods)
    if np.any(off > GRID_TOLERANCE):
        i = int(np.argmax(off > GRID_TOLERANCE))
        raise ReplayInputError(
            f"{path}, line {lines[i]}: {TIME_COLUMN}={float(t[i])!r} s is {off[i]:.3f} control periods off "
            f"the grid t_0 + k * {dt} s (tolerance {GRID_TOLERANCE}); resample the log to the "
            f"control period or set plant.control_period to the log's sampling interval")
    if periods[-1] > MAX_REPLAY_S / dt:
        i = int(np.argmax(np.diff(periods))) + 1
        raise ReplayInputError(
            f"{path}: the log spans {float(t[-1] - t[0]):.6g} s ({int(periods[-1])} control periods of {dt} s); "
            f"a replay is limited to {MAX_REPLAY_S:g} s (one hour of rig time: about a minute of compute per "
            f"10^7 periods and, with --noise, 24 bytes of noise draws per period); the longest gap ends at line "
            f"{lines[i]} ({float(t[i] - t[i - 1]):.6g} s): split the log or fix its time column")
    same = np.flatnonzero(np.diff(periods) < 1)
    if same.size:
        i = int(same[0]) + 1
        raise ReplayInputError(f"{path}, line {lines[i]}: less than one control period ({dt} s) "
                               f"after the previous row")
    umax = plant.spool_max
    raw = data[:, 1]
    u = (raw - VOLT_CENTRE) / VOLT_SPAN * umax if has_v else raw.copy()
    lo, hi = (0.0, 10.0) if has_v else (-umax, umax)
    clipped = (raw < lo) | (raw > hi)
    if clipped.any():
        i = int(np.argmax(clipped))
        worst = float(raw[clipped][np.argmax(np.abs(raw[clipped] - (lo + hi) / 2))])
        unit = "V" if has_v else "m"
        msg = (f"{path}: {int(clipped.sum())} command(s) outside the valve range [{lo}, {hi}] {unit} "
               f"(first at line {lines[i]}: {float(raw[i])!r}; worst {worst!r})")
        if strict:
            raise ReplayInputError(msg)
        warnings.warn(msg + "; clipped to the range", ReplayWarning, stacklevel=2)
    u = np.clip(u, -umax, umax)
    load = data[:, 2].copy() if len(cols) == 3 else None
    return CommandLog(t=t.copy(), u=u, clipped=clipped, load=load, periods=periods,
                      unit="V" if has_v else "m")


# ---------------------------------------------------------------------------------------
# simulation


@njit(cache=True)
def _sample_row(s: np.ndarray, p: np.ndarray, out: np.ndarray) -> None:
    """Physical values of the state at its current time into ``out`` (the _N_SIM columns)."""
    ffr, _, fload, fstop = K._forces(s[: K.N_CONT], s[K.S_T], p)
    spool = s[K.S_SP] if int(p[K.P_VORD]) > 0 else s[K.S_UCMD]
    mdl, mdr = K.mass_flows(s, p)
    a, b = K.alpha_beta(s[K.S_T], p)
    sl = p[K.P_SL]
    sr = p[K.P_SR]
    out[0] = fload
    out[1] = s[K.S_X]
    out[2] = s[K.S_V]
    out[3] = s[K.S_PL]
    out[4] = s[K.S_PR]
    out[5] = sl * s[K.S_PL] - sr * s[K.S_PR]
    out[6] = spool
    out[7] = s[K.S_PLM]
    out[8] = s[K.S_PRM]
    out[9] = s[K.S_XM]
    out[10] = s[K.S_VF]
    out[11] = sl * s[K.S_PLM] - sr * s[K.S_PRM]
    out[12] = mdl
    out[13] = mdr
    out[14] = ffr
    out[15] = fstop
    out[16] = a
    out[17] = b


@njit(cache=True)
def _replay_block(s: np.ndarray, p: np.ndarray, u: np.ndarray, load: np.ndarray, use_load: bool,
                  periods: np.ndarray, noise: np.ndarray, r0: int, r1: int, out: np.ndarray) -> None:
    """Rows r0..r1-1: sample row r, then hold u[r] (and load[r]) until row r + 1.

    ``noise`` holds the standard normals of periods periods[r0] + 1 .. periods[r1 - 1] + 1
    (one row per period, in order); ``out`` gets rows r0..r1-1 at 0..r1-r0-1.
    """
    n_rows = u.shape[0]
    k = 0
    for r in range(r0, r1):
        if use_load:
            p[K.P_LF0] = load[r]
        s[K.S_UCMD] = u[r]
        _sample_row(s, p, out[r - r0])
        if r + 1 < n_rows:
            for _ in range(periods[r + 1] - periods[r]):
                K.rk4_period(s, u[r], p)
                K.measure(s, p, noise[k, 0], noise[k, 1], noise[k, 2], False)
                k += 1


def replay(plant: PlantParams, log: CommandLog, noise: bool = False, seed: int = 0) -> np.ndarray:
    """Run ``plant`` open loop under ``log``; return the (N, len(OUTPUT_COLUMNS)) table.

    The state starts from the plant's ``initial_*`` values at model time 0 (the first row).
    ``noise``: sensor noise from ``numpy.random.default_rng(seed)`` (first sample, then one
    (3,) draw per control period: left pressure, right pressure, position), else none.
    """
    p = plant.to_array()
    use_load = log.load is not None
    if use_load:
        if plant.load_mode not in ("free", "force"):
            raise ConfigError(
                f"the log has a {LOAD_COLUMN!r} column but the plant's load_mode is "
                f"{plant.load_mode!r}: use 'free' or 'force' (the logged force replaces it)")
        p[K.P_LMODE] = 1.0  # 'force'
        p[K.P_LFA] = 0.0
    load = log.load if log.load is not None else np.zeros(0)
    rng = np.random.default_rng(seed) if noise else None
    s = np.zeros(K.N_STATE)
    first = rng.standard_normal(3) if rng is not None else np.zeros(3)
    K.reset_state(s, p, first[0], first[1], first[2])
    n = len(log.t)
    out = np.empty((n, _N_OUT))
    out[:, 0] = log.t
    out[:, 1] = log.u
    out[:, 2] = VOLT_CENTRE + log.u / plant.spool_max * VOLT_SPAN
    out[:, 3] = log.clipped
    sim = np.empty((min(n, _CHUNK), _N_SIM))
    for r0 in range(0, n, _CHUNK):
        r1 = min(r0 + _CHUNK, n)
        n_per = int(log.periods[min(r1, n - 1)] - log.periods[r0])
        nz = rng.standard_normal((n_per, 3)) if rng is not None else np.zeros((n_per, 3))
        _replay_block(s, p, log.u, load, use_load, log.periods, nz, r0, r1, sim)
        out[r0:r1, 4:] = sim[: r1 - r0]

    check_log(out, plant, "simulate")  # never a CSV with NaN cells: DivergenceError (plant, time)
    return out


# ---------------------------------------------------------------------------------------
# writing


def write_states(path: str | Path, table: np.ndarray, columns: tuple[str, ...] = OUTPUT_COLUMNS) -> None:
    """Write ``table`` as CSV with a header, atomically (temporary file, then rename)."""
    path = Path(path)
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.is_dir():
        raise ConfigError(f"output directory {parent} does not exist")
    if table.shape[1] != len(columns):
        raise ValueError(f"table has {table.shape[1]} columns, {len(columns)} names given")
    fmt = ["%d" if c == "command_clipped" else "%.12g" for c in columns]
    with atomic_write(path, "w", newline="") as fh:
        # + 0.0 turns -0.0 into 0.0 (a flow of "-0" puzzles readers)
        np.savetxt(fh, table + 0.0, fmt=fmt, delimiter=",", header=",".join(columns), comments="")


# ---------------------------------------------------------------------------------------
# command line


def parse_overrides(items: list[str]) -> dict[str, object]:
    """``["mass=0.5", "valve_order=1", "load_mode=free"]`` -> typed PlantParams overrides."""
    fields = {f.name: f for f in dataclasses.fields(PlantParams)}
    out: dict[str, object] = {}
    for item in items:
        name, sep, text = item.partition("=")
        name, text = name.strip(), text.strip()
        if not sep or not name:
            raise ConfigError(f"--set {item!r}: expected NAME=VALUE")
        if name not in fields:
            raise ConfigError(f"--set {name}: unknown plant parameter")
        if name in ("load_mode", "valve_characteristic"):
            out[name] = text
            continue
        try:
            val = float(text)
        except ValueError:
            raise ConfigError(f"--set {name}={text!r}: not a number ({PlantParams.unit(name)})") from None
        if name in ("valve_order", "substeps"):
            if not val.is_integer():
                raise ConfigError(f"--set {name}={text!r}: must be an integer")
            out[name] = int(val)
        else:
            out[name] = val
    return out


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``pneumatic-force simulate``."""
    parser.description = (
        "Replay a logged spool-command CSV open loop through the plant model and write the "
        "simulated states (columns and units: pydoc pneumatic_env.replay, docs/model.md).")
    parser.add_argument("--preset", "--config", dest="config", default="paper_rig", metavar="PRESET",
                        help="preset name in configs/ or a YAML path; its fixed plant is used (default: "
                             "paper_rig; --config is the old spelling)")
    parser.add_argument("--input", required=True, type=Path,
                        help=f"command CSV: {TIME_COLUMN} [s], {VOLT_COLUMN} [V, 0..10, 5 centred] or "
                             f"{METRE_COLUMN} [m], optional {LOAD_COLUMN} [N]")
    parser.add_argument("-o", "--output", "--out", dest="output", required=True, type=Path,
                        help="states CSV to write")
    parser.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                        help="override a plant parameter (SI units), e.g. --set initial_pressure_left=3e5")
    parser.add_argument("--noise", action="store_true", help="simulate sensor noise (default: off)")
    parser.add_argument("--seed", type=int, default=0, help="noise seed (default 0)")
    parser.add_argument("--strict", action="store_true",
                        help="refuse commands outside the valve range instead of clipping them")


def main(args: argparse.Namespace) -> int:
    """Run ``pneumatic-force simulate``; returns the exit code."""
    inp, outp = Path(args.input), Path(args.output)
    if inp.resolve() == outp.resolve():
        raise ConfigError(f"--output {outp} is the input file: refusing to overwrite the log")
    prepare_output_file(outp)  # a folder, a missing folder, a read-only file: refused before the replay
    cfg = make_config(args.config)
    plant = cfg.plant.replace(**parse_overrides(args.set)) if args.set else cfg.plant
    if cfg.randomize:
        print(f"note: the config's randomize block ({sorted(cfg.randomize)}) is ignored; "
              "replaying the fixed plant", file=sys.stderr)
    t0 = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", ReplayWarning)
        log = read_commands(inp, plant, strict=args.strict)
    for w in caught:
        print(f"warning: {w.message}", file=sys.stderr)
    table = replay(plant, log, noise=args.noise, seed=args.seed)
    write_states(outp, table)
    wall = time.perf_counter() - t0
    print(f"simulate: {len(log.t)} rows, {log.n_periods * plant.control_period:.6g} s of plant time "
          f"({log.n_periods} control periods), {int(log.clipped.sum())} clipped, noise "
          f"{f'on (seed {args.seed})' if args.noise else 'off'} -> {outp} in {wall:.2f} s")
    return 0
