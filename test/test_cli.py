"""The offline command-line tools as a user runs them."""

import subprocess
import sys
from pathlib import Path

import pytest
from mpd_l1_controller.designs import DESIGNS, listing
from mpd_rig.processes.launcher import executable
from mpd_rig.scenarios import DEFAULT_SCENARIO
from mpd_rig.timeseries import COLUMNS, read_csv

REQUIRED = ("t", "r", "p_bit", "p_bit_est", "q_bit", "q_bit_est", "u_c", "z_c", "q_pump",
            "p_choke", "p_pump")


def cli(*args, cwd=None):
    return subprocess.run([executable(args[0]), *args[1:]], capture_output=True, text=True,
                          cwd=cwd, timeout=120)


def test_mpd_sim_lists_the_paper_scenarios():
    out = cli("mpd-sim", "--list")
    assert out.returncode == 0, out.stderr
    for name in ("paper_decoupled", "paper_integrated", "paper_delay_unmodified",
                 "paper_delay_compensated", "paper_steps", "paper_pump_drop"):
        assert name in out.stdout


def test_mpd_sim_writes_timeseries_and_figure(tmp_path):
    out = cli("mpd-sim", "paper_steps", "--out", str(tmp_path / "run"))
    assert out.returncode == 0, out.stderr
    data = read_csv(tmp_path / "run" / "timeseries.csv")
    assert set(REQUIRED) <= set(data) and tuple(data) == COLUMNS
    assert len(data["t"]) == 15001 and data["t"][-1] == pytest.approx(150.0)
    assert data["r"][-1] == 380.0
    png = (tmp_path / "run" / "figures.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 20000
    assert "controller.r: 340.0 -> 360.0" in out.stdout


@pytest.mark.parametrize("args, message", [
    (("no_such_scenario",), "unknown scenario"),
    (("paper_integrated", "--set", "plant.q_pump=0.5"), "above its maximum"),
    (("paper_integrated", "--set", "plant.q_pmp=0.01"), "unknown parameter"),
    (("paper_integrated", "--set", "controller.a_m=0.2"), "a_m"),
    # 1e9 is a number (YAML 1.2, as rcl reads parameter files), just out of range
    (("paper_integrated", "--set", "controller.r=1e9"), "r = 1000000000.0 is above its maximum"),
    (("paper_integrated", "--set", "controller.gamma_c=0.004"), "gamma_omega, gamma_theta"),
])
def test_mpd_sim_rejects_bad_input_with_reason(tmp_path, args, message):
    out = cli("mpd-sim", *args, "--out", str(tmp_path / "x"))
    assert out.returncode == 2
    assert message in out.stderr


def test_mpd_scenario_check_reports_file_line_and_key(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: bad\nduration: 10\nevents:\n"
                   "  - {t: 1, node: plant, parameter: q_pump, value: -1}\n")
    out = cli("mpd-scenario", "check", str(bad))
    assert out.returncode == 2
    assert f"{bad}:4: events[0].value: q_pump = -1.0 is below its minimum" in out.stderr
    assert cli("mpd-scenario", "check", "paper_pump_drop").returncode == 0


def test_mpd_scenario_check_lists_every_error(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: bad\nduration: 10\ninitial:\n  plant: {q_pump: 0.5, q_pmp: 1}\n"
                   "events:\n  - {t: 1, node: plant, parameter: q_pump, value: -1}\n"
                   "  - {t: 20, node: controller, parameter: r, value: 340.0}\n"
                   "  - {t: 2, node: controller, parameter: r, value: 2e9}\n")
    out = cli("mpd-scenario", "check", str(bad))
    assert out.returncode == 2
    for where, why in (("4: initial.plant.q_pump", "above its maximum"),
                       ("4: initial.plant.q_pmp", "unknown parameter"),
                       ("6: events[0].value", "below its minimum"),
                       ("7: events[1].t", "outside the run"),
                       ("8: events[2].value", "above its maximum")):
        assert f"{bad}:{where}: " in out.stderr and why in out.stderr, out.stderr


@pytest.mark.ros  # mpd-replay starts rclpy before it opens the bag
def test_bag_tools_refuse_a_file_that_is_not_a_bag(tmp_path):
    junk = tmp_path / "junk.mcap"
    junk.write_bytes(b"not an mcap file")
    for tool in ("mpd-kpi", "mpd-plot", "mpd-replay"):
        out = cli(tool, str(junk))
        assert out.returncode != 0 and "not a readable MCAP bag" in out.stderr, out.stderr
        assert "Traceback" not in out.stderr



def test_mpd_replay_refuses_a_negative_delay_or_rate(tmp_path):
    for option in (("--delay", "-1"), ("--rate", "-2")):
        out = cli("mpd-replay", str(tmp_path / "bag"), *option)
        assert out.returncode == 2 and "must be >= 0" in out.stderr, out.stderr

def test_mpd_l1_check_reports_condition_9_and_the_loop_poles():
    # aggressive_9: the design that meets (9) over the envelope, unstable with the 1 s delay
    out = cli("mpd-l1-check", "--design", "aggressive_9")
    assert out.returncode == 0, out.stderr
    assert "L1-norm condition (9)" in out.stdout and "Plant envelope" in out.stdout
    assert "input delay 1.0 s, tau_0 = 0.0 s: |z| = 1.0064" in out.stdout
    assert "unstable" in out.stdout.split("tau_0 = 0.0 s: |z| = 1.0064")[1].splitlines()[0]
    # it meets (9) over the plant envelope, not with L = Θ of θ̂'s projection set
    assert "Condition (9) holds over the plant envelope with L = max |theta| of the plant " \
           "(0.396)" in out.stdout
    assert "it does not (first table)" in out.stdout and "stability rests" not in out.stdout


def test_mpd_l1_check_judges_condition_9_also_at_the_monte_carlo_actuator_damping():
    # SEARCH_9 meets (9) with the well's actuator (ζ 0.7; 0.96 at the softest plant) and
    # with ζ 0.5 (0.89), not with ζ 1.0 (1.10): the verdict names the damping it fails at
    out = cli("mpd-l1-check", "--design", "search_9")
    assert out.returncode == 0, out.stderr
    assert out.stdout.startswith("controller design search_9 (from command line)\n")
    tables = out.stdout.split("damped at zeta = ")
    assert len(tables) == 3 and tables[1].startswith("0.5") and tables[2].startswith("1.0")
    verdicts = [[line.split()[-1] for line in block.split("\n\n")[0].splitlines()
                 if line.split() and line.split()[0].startswith("-")]
                for block in (tables[0].split("Plant envelope")[1].split("\n", 1)[1],
                              tables[1], tables[2])]
    assert verdicts == [["holds"] * 3, ["holds"] * 3, ["holds", "holds", "met"]], verdicts
    assert "stability rests on the simulated envelope" in out.stdout


def test_the_executables_are_in_lib_pkg_of_the_venv():
    # colcon installs console scripts where `ros2 run` looks: <prefix>/lib/<package>/
    prefix = Path(sys.executable).parent.parent
    assert executable("plant_node") == str(prefix / "lib" / "mpd_plant_sim" / "plant_node")
    assert executable("mpd-sim") == str(prefix / "lib" / "mpd_rig" / "mpd-sim")


@pytest.mark.parametrize("argv", [["mpd-sim", "--list"], ["mpd-l1-check"]])
def test_a_reader_that_goes_away_stops_the_tool_quietly(argv):
    # `mpd-sim --list | head -1`: the reader has gone before the tool writes (here: the pipe
    # is closed at once); the tool stops with status 1 and no traceback (it used to die with
    # BrokenPipeError)
    proc = subprocess.Popen([executable(argv[0]), *argv[1:]], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE)
    proc.stdout.close()
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 1 and b"Traceback" not in err, err.decode()


@pytest.mark.parametrize("tool", ["mpd-sim", "mpd-montecarlo", "mpd-margins", "mpd-benchmark",
                                  "mpd-l1-check"])
def test_design_list_prints_every_design_with_its_description(tool):
    out = cli(tool, "--design", "list")
    assert out.returncode == 0, out.stderr
    assert out.stdout == listing() + "\n"


@pytest.mark.parametrize("tool", ["mpd-sim", "mpd-montecarlo", "mpd-margins", "mpd-benchmark",
                                  "mpd-l1-check"])
def test_a_bad_design_is_refused_with_the_names(tool):
    out = cli(tool, "--design", "fast")
    assert out.returncode == 2
    assert ("argument --design: unknown design 'fast'; the designs are: "
            f"{', '.join(DESIGNS)} (--design list)") in out.stderr


def test_mpd_sim_takes_set_over_design_over_the_scenarios_design(tmp_path):
    def first_lines(*args):
        out = cli("mpd-sim", "paper_delay_compensated", "--duration", "1", "--no-plot",
                  "--out", str(tmp_path / "x"), *args)
        assert out.returncode == 0, out.stderr
        return out.stdout.splitlines()

    lines = first_lines()
    assert lines[0] == "controller design paper (from scenario paper_delay_compensated)"
    assert lines[1].startswith(f"  from design paper: a_m {DESIGNS['paper'].values['a_m']},")
    lines = first_lines("--design", "gentle")
    assert lines[0] == "controller design gentle (from command line)"
    assert "  from scenario paper_delay_compensated: r 340.0, tau_0 0.9" in lines
    lines = first_lines("--design", "gentle", "--set", "controller.design=search_9",
                        "--set", "controller.k=-0.12")
    assert lines[0] == "controller design search_9 (from command line)"
    assert "  from command line: k -0.12" in lines


def test_mpd_scenario_default_names_the_default_scenario():
    out = cli("mpd-scenario", "default")
    assert out.returncode == 0 and out.stdout == f"{DEFAULT_SCENARIO}\n"


def test_the_papers_design_is_unstable_with_the_unmodified_delay_only():
    # why the delay scenarios name it: the paper's claim is about its bandwidth
    out = cli("mpd-l1-check", "--design", "paper")
    assert out.returncode == 0, out.stderr
    poles = [line for line in out.stdout.splitlines() if line.startswith("  input delay")]
    assert [line.split(", ")[1].split(": ")[0] for line in poles] == ["tau_0 = 0.0 s"] * 2 + [
        "tau_0 = 0.9 s"]
    assert [line.split("), ")[1].split(";")[0] for line in poles] == ["stable", "unstable",
                                                                      "stable"]
