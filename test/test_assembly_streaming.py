"""Streaming the run's rows (the monitor's CSV): the same rows as the whole-run assembly.

The message streams are built from an offline run of topside_dropout, as the nodes publish
them: frames of 5 samples ending at the control instants, the command and the controller
state after the estimate they answer, no top-side or estimate frames during the outage (the
truth goes on) and, meanwhile, the controller's holds repeating the step it last answered.
"""

import math
import random
from dataclasses import replace

import numpy as np
import pytest
from mpd_common.ros.frames import make_frame
from mpd_interfaces.msg import (
    BottomholeEstimateFrame,
    BottomholeTruthFrame,
    ChokeCommand,
    ControllerState,
    TopsideFrame,
)
from mpd_rig.observers.assembly import RunAssembler
from mpd_rig.offline.simulation import Rig
from mpd_rig.scenarios import get_scenario
from mpd_rig.timeseries import COLUMNS, CsvWriter, read_csv, write_csv

FRAME = 5  # samples per frame: 50 ms control period, 10 ms plant sample
NAN = math.nan


def _frame(cls, samples, fields):
    columns = {f: [s[f] for s in samples] for f in ("step", "t", *fields)}
    return make_frame(cls, **columns)


def _control(step, cmd):
    """The ChokeCommand and ControllerState of one controller answer (as the node builds)."""
    out = cmd.output
    command = ChokeCommand(step=step, u_c=cmd.u_c, mode=cmd.mode,
                           saturated=bool(out.saturated) if out is not None else False)
    state = ControllerState(step=step, r=cmd.r, u_c=cmd.u_c)
    if out is not None:
        state.p_bit_hat, state.omega_hat, state.theta_hat = out.p_hat, out.omega_hat, \
            out.theta_hat
        state.sigma_hat, state.eta_hat = out.sigma_hat, out.eta_hat
    else:
        state.p_bit_hat = state.omega_hat = state.theta_hat = NAN
        state.sigma_hat = state.eta_hat = NAN
    return command, state


def rig_streams(duration=70.0):
    """Per stream (topside, truth, estimate, command, state), its messages in order; each
    item is (period, message) so the natural order of one period can be rebuilt."""
    streams = {k: [] for k in ("topside", "truth", "estimate", "command", "state")}
    pending = {"topside": [], "truth": [], "estimate": []}
    last_answered = None
    period = 0
    for s, est, ctl in Rig(replace(get_scenario("topside_dropout"), duration=duration)).steps():
        y = s.topside
        pending["truth"].append({"step": s.step, "t": s.t, "p_bit": s.p_bit, "q_bit": s.q_bit})
        if est is not None:
            e = est.estimate
            pending["topside"].append({"step": s.step, "t": s.t, "q_pump": y.q_pump,
                                       "p_choke": y.p_choke, "p_pump": y.p_pump,
                                       "q_choke": y.q_choke, "q_back": y.q_back, "z_c": y.z_c})
            pending["estimate"].append({"step": s.step, "t": s.t, "p_bit_est": e.p_bit,
                                        "q_bit_est": e.q_bit, "zeta_est": e.raw.zeta,
                                        "p_bit_correction": e.correction})
        if s.step % FRAME == 0:
            for kind, cls, fields in (
                    ("topside", TopsideFrame, ("q_pump", "p_choke", "p_pump", "q_choke",
                                               "q_back", "z_c")),
                    ("truth", BottomholeTruthFrame, ("p_bit", "q_bit")),
                    ("estimate", BottomholeEstimateFrame, ("p_bit_est", "q_bit_est",
                                                           "zeta_est", "p_bit_correction"))):
                if pending[kind]:
                    streams[kind].append((period, _frame(cls, pending[kind], fields)))
                    pending[kind] = []
        cmd = ctl.command
        if cmd is not None:
            if est is not None:
                last_answered = s.step
            if est is not None or s.step % 100 == 0:  # a hold once a sim second, as the node
                command, state = _control(last_answered, cmd)
                streams["command"].append((period, command))
                streams["state"].append((period, state))
        if s.step % FRAME == 0:
            period += 1
    return streams


def natural_order(streams):
    """Period by period: topside, truth, estimate frames, then command and state."""
    items = [(period, rank, m) for rank, kind in enumerate(streams)
             for period, m in streams[kind]]
    return [m for _, _, m in sorted(items, key=lambda x: (x[0], x[1]))]


def shuffled_order(streams, seed):
    """A random merge of the streams: each stream stays in its order, across streams anything
    goes within a few periods."""
    rng = random.Random(seed)
    merged = []
    for kind in streams:  # jittered keys, sorted: the stream's own order is kept
        keys = sorted(period + rng.uniform(-2.0, 2.0) for period, _ in streams[kind])
        merged += [(k, m) for k, (_, m) in zip(keys, streams[kind], strict=True)]
    return [m for _, m in sorted(merged, key=lambda x: x[0])]


def whole(messages):
    run = RunAssembler()
    for m in messages:
        assert run.add(m)
    return run.columns()


def streamed(messages, pop_every, bound=12_000):
    """Pop the final rows every ``pop_every`` messages; the columns joined, the assembler and
    the most rows it held at once."""
    run = RunAssembler(bound=bound)
    parts, most = [], 0
    for i, m in enumerate(messages):
        assert run.add(m)
        most = max(most, len(run.rows))
        if i % pop_every == 0:
            parts.append(run.pop_final())
    parts.append(run.pop_all())
    return {c: np.concatenate([p[c] for p in parts]) for c in COLUMNS}, run, most


def assert_same(a, b):
    assert list(a) == list(b) == list(COLUMNS)
    for c in COLUMNS:
        np.testing.assert_array_equal(a[c], b[c], err_msg=c)  # NaN where NaN, bit-equal


@pytest.fixture(scope="module")
def streams():
    return rig_streams()


def test_the_streams_cover_an_outage_and_held_commands(streams):
    data = whole(natural_order(streams))
    assert len(data["t"]) == 7001
    t = data["t"]
    lost = (t >= 60.0) & (t < 65.0)
    assert np.isnan(data["p_bit_est"][lost]).all() and np.isnan(data["p_pump"][lost]).all()
    assert not np.isnan(data["p_bit"]).any() and not np.isnan(data["p_bit_est"][~lost]).any()
    assert (data["mode"][lost] == ChokeCommand.MODE_HOLD).all()
    # held between control instants: u_c changes only at multiples of 5 steps
    changed = np.flatnonzero(np.diff(data["u_c"][:5000]) != 0.0) + 1
    assert len(changed) > 100 and (changed % FRAME == 0).all()


def test_before_the_outage_the_columns_are_the_offline_run(streams):
    data = whole(natural_order(streams))
    offline = Rig(replace(get_scenario("topside_dropout"), duration=70.0)).run().data
    before = data["t"] < 59.9
    for c in COLUMNS:
        np.testing.assert_array_equal(data[c][before], offline[c][before], err_msg=c)


@pytest.mark.parametrize("pop_every", [1, 7, 400])
def test_streamed_rows_equal_the_whole_run_in_the_natural_order(streams, pop_every):
    messages = natural_order(streams)
    rows, run, most = streamed(messages, pop_every)
    assert_same(rows, whole(messages))
    assert run.late == 0 and not run.rows and not run.commands and not run.states
    if pop_every == 1:  # a row waits for the next control instant, or for the outage's end
        assert most <= 520
        assert len(run._recent) == run.keep


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_streamed_rows_equal_the_whole_run_in_any_order_across_streams(streams, seed):
    messages = shuffled_order(streams, seed)
    assert messages != natural_order(streams)
    rows, run, _ = streamed(messages, pop_every=3)
    assert_same(rows, whole(messages))
    assert_same(rows, whole(natural_order(streams)))
    assert run.late == 0


def test_rows_are_popped_at_the_bound_when_streams_stop_and_late_values_counted(streams):
    # only the truth comes (the top side, the estimator and the controller are gone)
    truth = [m for _, m in streams["truth"]]
    rows, run, most = streamed(truth, pop_every=1, bound=100)
    assert most <= 100 + FRAME + 1
    assert_same(rows, whole(truth))
    # a top-side frame for rows already popped: counted, not added
    topside = streams["topside"][10][1]
    run.add(topside)
    assert run.late == len(topside.step) and not run.rows
    # a command too
    run.add(streams["command"][10][1])
    assert run.late == len(topside.step) + 1


def test_rows_beyond_the_bound_are_popped_incomplete_and_the_rest_waits():
    run = RunAssembler(bound=10)
    run.add(make_frame(TopsideFrame, step=range(0, 30), t=[k * 0.01 for k in range(30)],
                       p_pump=[1.0] * 30, p_choke=[2.0] * 30, q_pump=[3.0] * 30,
                       q_choke=[4.0] * 30, q_back=[5.0] * 30, z_c=[0.5] * 30))
    rows = run.pop_final()
    assert list(rows["t"]) == [k * 0.01 for k in range(19)]  # 29 - 19 > 10
    assert np.isnan(rows["p_bit"]).all() and (rows["p_pump"] == 1.0).all()
    assert sorted(run.rows) == list(range(19, 30))
    run.add(ChokeCommand(step=25, u_c=0.3, mode=0))
    run.add(ControllerState(step=25, r=340.0))
    run.add(make_frame(BottomholeTruthFrame, step=range(19, 30),
                       t=[k * 0.01 for k in range(19, 30)], p_bit=[7.0] * 11, q_bit=[8.0] * 11))
    assert len(run.pop_final()["t"]) == 0  # rows 19.. still wait for the estimate
    run.add(make_frame(BottomholeEstimateFrame, step=[29], t=[0.29], p_bit_est=[9.0],
                       q_bit_est=[1.0], zeta_est=[0.0], p_bit_correction=[0.0]))
    rows = run.pop_final()  # the estimator is past 19..24 (and 25, answered); 26.. not answered
    assert list(rows["t"]) == [k * 0.01 for k in range(19, 25)]
    assert list(run.pop_all()["u_c"]) == [0.3] * 5
    assert run.late == 0


def test_latest_and_columns_while_streaming(streams):
    run = RunAssembler()
    assert run.latest()[0] == {}
    messages = natural_order(streams)[:200]
    for m in messages:
        run.add(m)
    run.pop_final()
    row, r, u = run.latest()
    last_command = [m for m in messages if isinstance(m, ChokeCommand)][-1]
    assert "p_bit" in row and "p_bit_est" in row and r == 340.0 and u == last_command.u_c
    assert row["t"] >= max(run.rows) * 0.01 - 0.05
    with pytest.raises(RuntimeError, match="popped"):
        run.columns()


# ----- the streaming CSV writer ------------------------------------------------------------


def _table(n, seed=0):
    rng = np.random.default_rng(seed)
    data = {c: rng.normal(size=n) * 10.0 ** rng.integers(-300, 300, size=n) for c in COLUMNS}
    data["t"] = np.arange(n) * 0.01
    data["mode"] = rng.integers(0, 4, size=n).astype(float)
    data["p_bit_est"][:: 7] = np.nan
    data["q_back"][:3] = [np.inf, -np.inf, -0.0]
    return data


def test_the_csv_writer_writes_the_bytes_of_write_csv(tmp_path):
    data = _table(1000)
    write_csv(tmp_path / "whole.csv", data)
    with CsvWriter(tmp_path / "streamed.csv", COLUMNS) as w:
        for a, b in ((0, 0), (0, 1), (1, 400), (400, 400), (400, 1000)):
            assert w.append({c: v[a:b] for c, v in data.items()}) == b - a
        assert w.rows == 1000
    assert (tmp_path / "streamed.csv").read_bytes() == (tmp_path / "whole.csv").read_bytes()
    back = read_csv(tmp_path / "streamed.csv")
    for c in COLUMNS:
        np.testing.assert_array_equal(back[c], data[c])


def test_the_csv_writer_refuses_other_columns(tmp_path):
    with CsvWriter(tmp_path / "x.csv", ("t", "p_bit")) as w:
        with pytest.raises(ValueError, match="do not match"):
            w.append({"t": np.zeros(2)})
        with pytest.raises(ValueError):
            w.append({"t": np.zeros(2), "p_bit": np.zeros(3)})
    with pytest.raises(ValueError, match="at least one"):
        CsvWriter(tmp_path / "y.csv", ())


def test_a_streamed_run_writes_the_csv_of_the_whole_run(streams, tmp_path):
    messages = natural_order(streams)
    write_csv(tmp_path / "whole.csv", whole(messages))
    run = RunAssembler()
    with CsvWriter(tmp_path / "streamed.csv", COLUMNS) as w:
        for i, m in enumerate(messages):
            run.add(m)
            if i % 50 == 0:
                w.append(run.pop_final())
        w.append(run.pop_all())
    assert (tmp_path / "streamed.csv").read_bytes() == (tmp_path / "whole.csv").read_bytes()


def _forged(cls, steps, **columns):
    return make_frame(cls, step=steps, t=[0.01 * k for k in steps], **columns)


def test_malformed_and_far_ahead_messages_are_refused_and_the_run_is_unchanged(streams):
    # what the nodes refuse must not end the monitor or gap the time series: a ragged frame
    # (it used to raise in zip), a frame spanning 40 s, an estimate and a command 1000 s
    # ahead of the top side (it used to make every later row "old" at once)
    messages = natural_order(streams)
    reference, _, _ = streamed(messages, 50)
    ragged = _forged(TopsideFrame, [3000, 3001], p_pump=[300.0], p_choke=[20.0, 20.0],
                     q_pump=[0.01] * 2, q_choke=[0.013] * 2, q_back=[0.0] * 2, z_c=[0.3] * 2)
    long = _forged(BottomholeTruthFrame, list(range(3000, 7000)), p_bit=[358.0] * 4000,
                   q_bit=[0.01] * 4000)
    ahead = _forged(BottomholeEstimateFrame, [121822], p_bit_est=[555.0], q_bit_est=[0.01],
                    zeta_est=[0.0], p_bit_correction=[0.0])
    command = ChokeCommand(step=121822, u_c=0.9)
    at = len(messages) // 3
    forged = messages[:at] + [ragged, long, ahead, command] + messages[at:]
    got, run, _ = streamed(forged, 50)
    assert_same(got, reference)
    assert run.refused == 4 and run.late == 0
    assert "ChokeCommand for step 121822: more than 12000 steps ahead" in run.last_refusal
    whole_run = RunAssembler()
    for m in forged[:at + 2]:
        whole_run.add(m)
    assert whole_run.refused == 2
    assert "spans 39.990 s of sim time" in whole_run.last_refusal
