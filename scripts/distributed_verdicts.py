"""The verdicts on the distributed plant: every controller on the Kaasa and the distributed plant
side by side, into ``docs/results/distributed/``.

    python scripts/distributed_verdicts.py        # from the repository's root

runs, offline (the estimator and the controllers keep their lumped internal models):

* ``mpd-benchmark`` T1-T7 (T6/T7: margins identified from the excited runs) for every named L1
  design and the PI, a column per controller and plant (``l1:default@distributed``), the
  estimator's error of each run among the KPIs;
* ``mpd-montecarlo paper_integrated -n 200`` with the default L1 and the PI on each plant;
* the paper's scenarios and their claims (``mpd-sim NAME --set plant.model=...``).

Writes ``benchmark.json`` (mpd-benchmark's results.json, its commit, machine, date and command
inside), ``report.md`` (its side-by-side table), ``montecarlo.json`` (per plant: the
command, the study's summary and its linearised loops' verdict) and ``paper_claims.json``
(per plant and scenario: each claim, measured, its limit, whether it holds), the last two
with commit, machine and date.
A step whose output is in ``--work`` from the same command is not run again (the Monte Carlo
resumes its stored chunks), so a stopped run continues where it stopped.
"""

from __future__ import annotations

import argparse
import json
import shlex
import sys
from pathlib import Path

from mpd_l1_controller.designs import DESIGNS
from mpd_rig.cli import benchmark, montecarlo
from mpd_rig.provenance import provenance

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "docs" / "results" / "distributed"
MODELS = ("kaasa", "distributed")
SCENARIO = "paper_integrated"
SEGMENTS = 20  #: cells per flow path of the distributed plant (mpd-benchmark's default)


def run_benchmark(work: Path, tests: str) -> dict:
    """mpd-benchmark on both plants, unless its result from the same command is in ``work``."""
    argv = ["--controller", "l1", "--controller", "pi", "--design", ",".join(DESIGNS),
            "--plant", ",".join(MODELS), "--out", str(work / "distributed")] + (
                ["--tests", tests] if tests else [])
    done = work / "distributed" / "results.json"
    command = shlex.join(["mpd-benchmark", *argv])
    if not (done.exists() and json.loads(done.read_text()).get("meta", {}).get("command")
            == command):
        print(f"$ {command}", flush=True)
        if benchmark.main(argv) not in (0, 1):  # 1: some run failed, still reported
            raise SystemExit(f"{command} failed")
    return json.loads(done.read_text())


def run_montecarlo(work: Path, model: str, runs: int) -> dict:
    """mpd-montecarlo of the default L1 and the PI on one plant (resumes its chunks)."""
    plant = [] if model == "kaasa" else ["--set", f"plant.model={model}", "--set",
                                         f"plant.segments={SEGMENTS}"]
    out = work / f"mc_{model}"
    argv = [SCENARIO, "-n", str(runs), *plant, "--out", str(out), "--no-plot"]
    command = shlex.join(["mpd-montecarlo", *argv])
    print(f"$ {command}", flush=True)
    if montecarlo.main(argv) != 0:
        raise SystemExit(f"{command} failed")
    study = json.loads((out / "results.json").read_text())
    return {"command": command, **{k: study[k] for k in (
        "scenario", "runs", "seed", "study_settings", "pass_definition", "linearised",
        "summary", "l1_win_rate_iae", "code_version", "wall_seconds")}}


def paper_claims() -> dict:
    """Each paper scenario's claims, offline, on each plant."""
    from mpd_rig.analysis.paper_claims import CHECKS, check
    from mpd_rig.offline.simulation import simulate
    from mpd_rig.scenarios import get_scenario

    claims: dict = {}
    for model in MODELS:
        plant = {"model": model} | ({"segments": SEGMENTS} if model == "distributed" else {})
        print(f"paper claims on the {model} plant ...", flush=True)
        claims[model] = {name: [{"text": c.text, "measured": c.measured, "limit": c.limit,
                                 "holds": c.holds}
                                for c in check(name, simulate(get_scenario(name),
                                                              {"plant": plant}).data)]
                         for name in sorted(CHECKS)}
    return claims


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--work", type=Path, default=Path("runs"),
                   help="work folder of the runs (default runs/)")
    p.add_argument("--out", type=Path, default=RESULTS, help="results folder")
    p.add_argument("--runs", type=int, default=200, help="Monte Carlo plants per plant (200)")
    p.add_argument("--tests", default="", help="benchmark tests, e.g. T6,T7 (default: all)")
    args = p.parse_args(argv)
    bench = run_benchmark(args.work, args.tests)
    studies = {m: run_montecarlo(args.work, m, args.runs) for m in MODELS}
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "benchmark.json").write_text(json.dumps(bench, indent=1) + "\n")
    (args.out / "report.md").write_text(
        (args.work / "distributed" / "report.md").read_text())
    (args.out / "montecarlo.json").write_text(json.dumps(
        {"meta": provenance(), "plants": studies}, indent=1) + "\n")
    (args.out / "paper_claims.json").write_text(json.dumps(
        {"meta": provenance(), "plants": paper_claims()}, indent=1) + "\n")
    print(f"wrote {args.out}/benchmark.json, report.md, montecarlo.json, paper_claims.json")
    return 0


if __name__ == "__main__":
    sys.exit(main())
