"""``mpd-benchmark``: the seven-test MPD choke-control benchmark (T1-T7) for one or more
controllers, and a side-by-side report.

    mpd-benchmark --controller l1 --controller pi \\
        --controller example="python examples/pi_controller.py" --out runs/bench

``l1`` and ``pi`` are ours and run offline (``--ros``: in the ROS rig, lock-step); any other
value is the command line of a controller node of your own (``NAME=CMD`` names it), run in the
ROS rig in lock-step in place of ours (README, "Bring your own controller"). Writes, into
--out: per controller and test the time series (``NAME/Tn.csv``), a figure per test
(``Tn.png``, every controller in it), ``results.json``, and the side-by-side table
``report.md`` and ``report.png``.

``--plant kaasa,distributed`` runs every controller on each plant model (``--segments`` cells
per path for the distributed one) and reports them side by side, a column per controller and
plant (``l1@distributed``); the estimator and the controllers keep their lumped models.
``--design default,gentle`` runs our L1 once per named design (columns ``l1:default``,
``l1:gentle``; with one design the column is ``l1``). results.json holds the commit, the
machine and the date of the run.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import shlex
import signal
import sys
import time
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from mpd_common.scenario import ScenarioError
from mpd_l1_controller.designs import listing
from mpd_plant_sim.params import MODELS, PlantParams

from ..analysis import benchmark as bench
from ..analysis.kpi import jsonable
from ..analysis.margins import identify_run, margins
from ..offline.simulation import Rig, simulate
from ..provenance import provenance
from ..scenarios import config_parameters, get_scenario
from ..timeseries import read_csv, write_csv
from .overrides import LIST, parse_design

OURS = ("l1", "pi")
RUN_TIMEOUT = 1800.0  #: wall seconds for one lock-step test run


@dataclass(frozen=True)
class Contender:
    """A controller under test: ours (law l1 or pi) or a command line of your own."""

    name: str
    law: str = ""  #: l1 or pi for ours
    command: tuple[str, ...] = ()
    regulates: str = "p_bit (estimate)"
    design: str = ""  #: our L1's named design ("": the scenario's, else the default)

    @property
    def params(self) -> dict[str, object]:
        """Our controller's parameters for this contender (none for yours)."""
        if not self.law:
            return {}
        return {"controller_type": self.law} | ({"design": self.design} if self.design else {})

    def describe(self, ros: bool) -> dict[str, str]:
        offline = self.law and not ros
        return {"regulates": self.regulates,
                "run": "offline (mpd-sim)" if offline else "ROS lock-step",
                "command": (", ".join(f"{n}={v}" for n, v in self.params.items()) if self.law
                            else shlex.join(self.command))}


def contender(text: str, regulates: dict[str, str], design: str = "") -> Contender:
    """``l1``, ``pi``, ``CMD`` or ``NAME=CMD``; ``design`` is the named design of our L1."""
    if text in OURS:
        return Contender(text, law=text, regulates=regulates.get(text, "p_bit (estimate)"),
                         design=design if text == "l1" else "")
    name, sep, command = text.partition("=")
    if not sep or " " in name:
        name, command = Path(shlex.split(text)[-1]).stem, text
    # the rig starts it in its run folder: a file named relative to here must still be found
    argv = tuple(os.path.abspath(a) if not a.startswith("-") and Path(a).is_file() else a
                 for a in shlex.split(command))
    if not argv:
        raise ValueError(f"empty controller command in {text!r}")
    return Contender(name, command=argv, regulates=regulates.get(name, "p_bit (estimate)"))


def designs(text: str) -> tuple[str, ...]:
    """``--design``'s comma-separated named designs of our L1 (distinct), or ``list``; the
    argparse ``type``."""
    names = tuple(n.strip() for n in text.split(","))
    if len(names) > 1 and (LIST in names or "" in names or len(set(names)) < len(names)):
        raise argparse.ArgumentTypeError(f"--design takes a design or distinct designs, "
                                         f"comma-separated, got {text!r}")
    return tuple(parse_design(n) for n in names)


def contenders(texts: list[str], regulates: dict[str, str],
               names: tuple[str, ...] = ()) -> list[Contender]:
    """The controllers of ``--controller``: our ``l1`` once per named design of ``names``
    (named ``l1:DESIGN`` when there are several), the others as :func:`contender`."""
    if len(names) < 2:
        return [contender(t, regulates, names[0] if names else "") for t in texts]
    who = []
    for t in texts:
        if t == "l1":
            who += [dataclasses.replace(contender(t, regulates, d), name=f"l1:{d}")
                    for d in names]
        else:
            who.append(contender(t, regulates))
    return who


def run_ros(test: bench.BenchTest, who: Contender, workdir: Path,
            plant: Mapping[str, object] = ()) -> dict[str, np.ndarray]:
    """One test in the ROS rig, lock-step, our controller or yours; ``plant``: plant node
    parameters (the model)."""
    from ..processes.launcher import RigProcesses

    scenario = get_scenario(test.scenario)
    domain = int(os.environ.get("ROS_DOMAIN_ID", "0")) or (os.getpid() % 100 + 101)
    params = {"plant": {"time_mode": "lockstep", "duration": float(scenario.duration),
                        **dict(plant)}}
    if who.law:
        params["controller"] = who.params
    rig = RigProcesses(workdir, domain, scenario=test.scenario, params=params,
                       controller_command=who.command)
    try:
        rig.start_rig()
        deadline = time.monotonic() + RUN_TIMEOUT
        while rig.alive("plant"):
            if not rig.alive("controller"):
                raise RuntimeError(f"{test.code}: the controller exited:\n"
                                   f"{rig.log('controller')[-2000:]}")
            if time.monotonic() > deadline:
                raise RuntimeError(f"{test.code}: no end after {RUN_TIMEOUT:g} s wall")
            time.sleep(0.2)
        if rig.wait("plant", 10.0) != 0:
            raise RuntimeError(f"{test.code}: the plant failed:\n{rig.log('plant')[-2000:]}")
        rig.wait("monitor", 120.0)
    finally:
        rig.stop_all()
    return read_csv(workdir / "timeseries.csv")


def run_test(test: bench.BenchTest, who: Contender, out: Path, ros: bool,
             plant: Mapping[str, object] = (), column: str = "") -> dict[str, np.ndarray]:
    """A test's time series: offline for ours unless ``ros``, else the ROS rig; ``plant``:
    plant parameters (the model), ``column``: the report's name of this run."""
    if who.law and not ros:
        return simulate(get_scenario(test.scenario),
                        {"controller": who.params, "plant": dict(plant)}).data
    return run_ros(test, who, out / (column or who.name) / f"{test.code}_rig", plant)


def plant_models(text: str, segments: int) -> dict[str, dict[str, object]]:
    """``--plant``'s comma-separated models: model -> plant parameters."""
    models = [m.strip() for m in text.split(",") if m.strip()]
    unknown = [m for m in models if m not in MODELS]
    if not models or unknown or len(set(models)) < len(models):
        raise ValueError(f"--plant takes distinct models of {', '.join(MODELS)}, got {text!r}")
    PlantParams(model="distributed", segments=segments)  # a clear error for a bad --segments
    return {m: {"model": m, **({"segments": segments} if m == "distributed" else {})}
            for m in models}


def scores(test: bench.BenchTest, data: dict[str, np.ndarray]) -> dict[str, object]:
    """The test's KPIs, with the identified margins for T6/T7 and their verdict against the
    margin criteria (:func:`mpd_rig.analysis.benchmark.margin_scores`)."""
    scenario = get_scenario(test.scenario)
    result = bench.score(test, data, scenario, float(config_parameters("controller")["r"]))
    if test.kind == bench.MARGINS:
        result.update(bench.margin_scores(margins(identify_run(data, scenario.excitation))),
                      excitation_amplitude=scenario.excitation.amplitude)
    return result


def figure(path: Path, test: bench.BenchTest, runs: dict[str, dict[str, np.ndarray]]) -> None:
    """p_bit and r, and the choke opening z_c, of every controller in one test."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax1, ax2) = plt.subplots(2, 1, sharex=True, figsize=(9, 6))
    for name, data in runs.items():
        ax1.plot(data["t"], data["p_bit"], label=f"{name}: p_bit")
        ax2.plot(data["t"], data["z_c"], label=name)
    scenario = get_scenario(test.scenario)
    t = next(iter(runs.values()))["t"]
    r_0 = float(config_parameters("controller")["r"])
    ax1.plot(t, bench.setpoint(scenario, t, r_0), "k--", lw=0.8, label="r")
    ax1.set_ylabel("bar")
    ax2.set_ylabel("choke opening z_c")
    ax2.set_xlabel("t (s)")
    ax1.set_title(f"{test.code} {test.title} ({test.scenario})")
    ax1.legend(fontsize=8)
    ax2.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def table_png(path: Path, results: dict, names: list[str]) -> None:
    """The side-by-side table as an image."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = bench.table_rows(results)
    fig, ax = plt.subplots(figsize=(4 + 1.8 * len(names), 0.3 * len(rows) + 1))
    ax.axis("off")
    cells = [[test.split(" ")[0], label, *values] for test, label, values in rows]
    table = ax.table(cellText=cells, colLabels=["test", "KPI", *names], loc="center")
    table.auto_set_font_size(False)
    table.set_fontsize(7)
    table.auto_set_column_width(list(range(len(names) + 2)))
    fig.tight_layout()
    fig.savefig(path, dpi=130, bbox_inches="tight")
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="mpd-benchmark", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--controller", action="append",
                        help="l1, pi, or a controller node's command line (NAME=CMD names it); "
                        "repeat to compare (required)")
    parser.add_argument("--out", type=Path, help="report folder (required)")
    parser.add_argument("--design", type=designs, metavar="NAMES",
                        help="named design of our l1 (default: each test scenario's, else "
                        "default), or several, comma-separated: a column each; 'list' "
                        "describes them")
    parser.add_argument("--tests", help="comma-separated subset, e.g. T1,T6 (default: all)")
    parser.add_argument("--ros", action="store_true", help="run ours in the ROS rig too")
    parser.add_argument("--regulates", action="append", default=[], metavar="NAME=WHAT",
                        help="what a controller regulates, for the report (default: "
                        "'p_bit (estimate)'), e.g. mine='p_choke (top-side)'")
    parser.add_argument("--plant", default="kaasa", metavar="MODELS",
                        help="plant models, comma-separated: kaasa (default), distributed; "
                        "several: side by side")
    parser.add_argument("--segments", type=int, default=20,
                        help="cells per flow path of the distributed plant (20)")
    args = parser.parse_args(argv)
    if args.design == (LIST,):
        print(listing())
        return 0
    for name in ("controller", "out"):
        if not getattr(args, name):
            parser.error(f"--{name} is required")
    # SIGTERM unwinds like Ctrl-C, so a rig being run is stopped (its nodes run in their own
    # process groups and would otherwise be left behind)
    signal.signal(signal.SIGTERM, lambda signum, frame: sys.exit(128 + signum))
    try:
        chosen = bench.tests(args.tests.split(",") if args.tests else None)
        regulates = dict(x.split("=", 1) for x in args.regulates)
        if args.design and len(args.design) > 1 and "l1" not in args.controller:
            raise ValueError("several designs need --controller l1")
        who = contenders(args.controller, regulates, args.design or ())
        if len({w.name for w in who}) < len(who):
            raise ValueError("two controllers with one name: use NAME=CMD")
        plants = plant_models(args.plant, args.segments)
        for test in chosen:
            get_scenario(test.scenario)
        for w in who:
            if w.law == "l1":  # the design each test's scenario gives our L1, and its values
                for test in chosen:
                    rig = Rig(get_scenario(test.scenario), {"controller": w.params})
                    print(f"{test.code} {w.name}: "
                          + rig.controller_resolution.report(brief=("config",)), flush=True)
    except (ValueError, ScenarioError) as exc:
        print(f"mpd-benchmark: error: {exc}", file=sys.stderr)
        return 2
    args.out.mkdir(parents=True, exist_ok=True)
    meta = {**provenance(), "command": shlex.join(["mpd-benchmark", *(
        sys.argv[1:] if argv is None else argv)])}
    columns = [(w.name if len(plants) == 1 else f"{w.name}@{model}", w, model)
               for w in who for model in plants]
    results: dict[str, dict[str, dict]] = {name: {} for name, _, _ in columns}
    for test in chosen:
        runs = {}
        for name, w, model in columns:
            t0 = time.monotonic()
            try:
                data = run_test(test, w, args.out, args.ros, plants[model], name)
            except (RuntimeError, TimeoutError, OSError) as exc:
                print(f"mpd-benchmark: {name} {test.code} failed: {exc}", file=sys.stderr)
                continue
            (args.out / name).mkdir(exist_ok=True)
            write_csv(args.out / name / f"{test.code}.csv", data)
            results[name][test.code] = scores(test, data)
            runs[name] = data
            print(f"{test.code} {name}: {time.monotonic() - t0:.1f} s", flush=True)
        if runs:
            figure(args.out / f"{test.code}.png", test, runs)
    about = {}
    for name, w, model in columns:
        about[name] = w.describe(args.ros)
        if len(plants) > 1 or model != "kaasa":
            about[name]["run"] += f", plant {model}" + (
                f" ({args.segments} segments)" if model == "distributed" else "")
    (args.out / "results.json").write_text(json.dumps(jsonable(
        {"meta": meta, "controllers": about, "results": results}), indent=1))
    report = bench.markdown(results, about)
    (args.out / "report.md").write_text(report)
    table_png(args.out / "report.png", results, [name for name, _, _ in columns])
    print(report)
    failed = sum(1 for name, _, _ in columns for t in chosen if t.code not in results[name])
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
