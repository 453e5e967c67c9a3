"""Does the gate keep a residual policy within 0.5 % of its base on smooth references, on rigs
it was never trained on?  Prints, per rig and per row group, the policy's mean rms change
against its own base (the zero residual, same plant, same noise) with and without the gate.

    python benchmarks/gate_check.py --policy residual_anticipate [--rigs paper_rig,second_rig,...]

Rigs: the presets ``paper_rig`` and ``second_rig`` and variants made here of them (not training
draws of any policy): ``big_bore`` (paper_rig with a 40 mm bore, 0.3 m stroke, 4 bar gauge
supply), ``slow_valve`` (second_rig with a 40 Hz valve), ``small_dead`` (paper_rig with a third
of its dead volumes and a 150 Hz valve).  Every row of the benchmark's ``all`` suite runs on
each rig's plant (one plant, the benchmark's noise seed), the base on the rig's nominal model
(as ``pneumatic-force benchmark --policy`` runs it: with the rig's own tuned gains when the
policy file's base follows the preset and the rig has them, else the training gains).  Smooth rows: references without a jump
(sine, triangle, chirp, random multi-sine), every load case included.

``--ramp`` compares dead-zone shapes of the same gate (``agents.gate``): ``file`` (the policy
file's own), ``shrink`` (the rule of the files written before the blend), or a blend width w
(0: a hard threshold); several, comma-separated, are run side by side.  The jump rows' lines
give the mean peak too, and the tooth's rms and peak.
"""

from __future__ import annotations

import argparse
import dataclasses
import tempfile
from pathlib import Path

import numpy as np

from evaluation.benchmark.run import load_policy_arg, run_policy
from evaluation.benchmark.suite import noise_seeds, resolve_scenarios
from evaluation.rig_variants import rig_path
from pneumatic_env.config import load_config
from pneumatic_env.controllers.nominal import nominal_model, policy_on_nominal
from pneumatic_env.env import draw_plants
from pneumatic_env.exceptions import PolicyLoadError

JUMPS = ("tooth", "square", "step")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--policy", default="residual_anticipate")
    ap.add_argument("--rigs", default="paper_rig,second_rig,big_bore,slow_valve,small_dead")
    ap.add_argument("--seed", type=int, default=0, help="noise seed of the rig's plant (the benchmark's default 0)")
    ap.add_argument("--ramp", default="file",
                    help="dead-zone shape(s), comma-separated: file, shrink, or a blend width w in [0, 1 - a0] (0: hard threshold)")
    args = ap.parse_args()
    pol = load_policy_arg(args.policy)
    variants = {"ungated": dataclasses.replace(pol, gate=None), "base": pol.zeroed()}
    for r in args.ramp.split(","):
        r = r.strip()
        if pol.gate is None:
            ap.error(f"--ramp {r}: the policy {args.policy} has no gate")
        try:
            ramp = pol.gate.ramp if r == "file" else None if r == "shrink" else float(r)
            gate = dataclasses.replace(pol.gate, ramp=ramp)
        except (ValueError, PolicyLoadError) as exc:
            ap.error(f"--ramp {r}: {exc}")
        variants[f"gated[{r}]"] = dataclasses.replace(pol, gate=gate)
    gated_names = [n for n in variants if n.startswith("gated")]
    scen = resolve_scenarios("all")
    smooth = np.array([s.kind not in JUMPS for s in scen])
    with tempfile.TemporaryDirectory() as tmp:
        for rig in args.rigs.split(","):
            path = rig_path(rig, Path(tmp))
            cfg, nom = load_config(path), nominal_model(path)
            plants = draw_plants(cfg, 1, args.seed)
            seeds = noise_seeds(args.seed, 1)
            rms, peak, ood = {}, {}, {}
            for name, p in variants.items():
                q = policy_on_nominal(p, nom, path)  # its base: the rig's tuned gains if the file follows the preset
                count = [0, 0]
                if q.gate is not None:
                    real = q.predict

                    def counting(obs, *a, _real=real, _count=count, _q=q, **k):
                        out = _real(obs, *a, **k)
                        _count[0] += int(np.sum(_q.last_info["ood"]))
                        _count[1] += int(obs.shape[0])
                        return out
                    q.predict = counting
                res = run_policy(q, scen, plants, seeds, follow=cfg.nominal_follows)
                rms[name], peak[name] = res.rms[0, :, 0], res.peak[0, :, 0]
                ood[name] = count[0] / max(count[1], 1)
            print(f"\n## {rig} ({path.name}); ood share of agent steps (gated): {ood[gated_names[0]]:.3f}")
            tooth = [i for i, s in enumerate(scen) if s.kind == "tooth"]
            for label, sel in (("smooth rows", smooth), ("jump rows", ~smooth)):
                for name in ("ungated", *gated_names):
                    ch = rms[name][sel] / rms["base"][sel] - 1
                    line = (f"{label:12s} {name:14s}: mean rms {rms[name][sel].mean():.3f} N vs base "
                            f"{rms['base'][sel].mean():.3f} N ({100 * (rms[name][sel].mean() / rms['base'][sel].mean() - 1):+.2f} %); "
                            f"worst row {100 * ch.max():+.2f} % ({scen[np.flatnonzero(sel)[np.argmax(ch)]].id}); "
                            f"rows > +0.5 %: {int(np.sum(ch > 0.005))}/{int(sel.sum())}")
                    if label == "jump rows":
                        line += f"; mean peak {peak[name][sel].mean():.1f} N vs base {peak['base'][sel].mean():.1f} N"
                        line += "".join(f"; {scen[i].id} rms {rms[name][i]:.3f} N peak {peak[name][i]:.1f} N "
                                        f"(base {rms['base'][i]:.3f} / {peak['base'][i]:.1f})" for i in tooth)
                    print(line)


if __name__ == "__main__":
    main()
