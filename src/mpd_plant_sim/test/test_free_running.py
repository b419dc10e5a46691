"""The free-running driver on a fake wall clock: when frames go out and commands apply."""

import heapq

import pytest
from mpd_plant_sim import free_running
from mpd_plant_sim.frames import FrameEnd, FramePublisher
from mpd_plant_sim.runtime import PlantSample

DT = 0.01


class _Clock:
    """The wall clock the driver reads (time.monotonic), advanced by the fake parts."""

    def __init__(self) -> None:
        self.now = 100.0

    def monotonic(self) -> float:
        return self.now


class _Publisher:
    def publish(self, msg) -> None:
        pass


class _RosNode:
    def create_publisher(self, *args):
        return _Publisher()


class _Plant:
    def __init__(self, t0: float) -> None:
        self.t0, self.k, self.dt, self.u_c = t0, 1, DT, 0.3

    @property
    def t(self) -> float:
        return self.t0 + self.k * DT


class _Runtime:
    """Sample k's interval uses u_c; each integration costs ``cost`` s of wall time."""

    def __init__(self, clock: _Clock, t0: float, cost: float) -> None:
        self.clock, self.cost, self.plant = clock, cost, _Plant(t0)
        self.applied: list[tuple[int, int]] = []  # (sample applied from, step answered)

    @property
    def t(self) -> float:
        return self.plant.t

    def command(self, u_c: float) -> None:
        self.applied.append((self.plant.k, round(u_c * 1e4)))

    def end_step(self) -> None:
        self.plant.k += 1
        self.clock.now += self.cost


class _Health:
    class alarms:  # noqa: N801 (the attribute the driver reads)
        active: set = set()

    def alarm(self, *args, **kwargs) -> None:
        pass


class _Node:
    def __init__(self, clock: _Clock, scale: float, cost: float) -> None:
        self.cfg = {"time_scale": scale, "command_timeout": 3.0}
        self.runtime = _Runtime(clock, 1.7, cost)
        self.frames = FramePublisher(_RosNode(), DT, 0.05, 0.05)
        self.health = _Health()
        self.ends: list[tuple[int, float]] = []  # (step, wall) of frames ending at a control

    def pause_due(self) -> bool:
        return False

    def finish_if_done(self) -> None:
        pass

    def take_sample(self):
        p = self.runtime.plant
        s = PlantSample(p.k, p.t, (0.0,) * 6, 0.0, 0.0, (), ())
        end = self.frames.add(s, p.u_c, False)
        if end is FrameEnd.CONTROL:
            self.ends.append((p.k, self.runtime.clock.now))
        return s, end


class _Executor:
    """A controller that answers each control frame ``latency`` s (wall) after it went out,
    announcing the next instant ``period`` s later; its u_c encodes the step it answers."""

    def __init__(self, node: _Node, clock: _Clock, latency: float, period: float) -> None:
        self.node, self.clock, self.latency, self.period = node, clock, latency, period
        self.pending: list[tuple[float, int]] = []
        self.seen = 0
        self.calls = 0

    def spin_once(self, timeout_sec: float) -> None:
        self.calls += 1
        for step, wall in self.node.ends[self.seen:]:
            heapq.heappush(self.pending, (wall + self.latency, step))
        self.seen = len(self.node.ends)
        if self.pending and self.pending[0][0] <= self.clock.now + timeout_sec:
            at, step = heapq.heappop(self.pending)
            self.clock.now = max(self.clock.now, at)
            self.node.frames.next_control = self.node.runtime.plant.t0 + step * DT + self.period
            self.node.free_driver.commanded(step / 1e4, self.node.runtime.t)
        else:
            self.clock.now += timeout_sec


def _run(monkeypatch, scale: float, latency: float, cost: float, steps: int = 2000):
    """Sample delays (applied from − answered) of every command, and the frames' lateness."""
    clock = _Clock()
    monkeypatch.setattr(free_running, "time", clock)
    monkeypatch.setattr(free_running, "shutdown_requested", lambda: False)
    node = _Node(clock, scale, cost)
    node.free_driver = free_running.FreeRunningDriver(node)
    node.frames.next_control = node.runtime.plant.t0 + DT
    node.free_driver.anchor()
    executor = _Executor(node, clock, latency, 0.05)
    while node.runtime.plant.k < steps:
        node.free_driver.run(executor)
    delays = [k - step for k, step in node.runtime.applied]
    late = [wall - node.free_driver._due_wall(node.runtime.plant.t0 + k * DT, scale)
            for k, wall in node.ends]
    _run.spins_per_frame = executor.calls / len(node.ends)
    return delays, late


@pytest.mark.parametrize("scale", [1.0, 40.0])
def test_on_time_frames_go_out_when_due_and_commands_apply_at_the_next_sample(monkeypatch,
                                                                               scale):
    delays, late = _run(monkeypatch, scale, latency=0.2 * DT / scale, cost=0.0)
    assert len(delays) > 300 and set(delays) == {1}
    assert max(abs(x) for x in late) < 1e-9  # each frame out exactly when its end is due
    # one executor call for the sleep the command cuts short, one for the rest of it: a
    # wake-up costs CPU (about 0.1 ms on this machine), so none is spent in between
    assert _run.spins_per_frame == pytest.approx(2.0, abs=0.01)


def test_a_late_command_misses_the_samples_it_came_too_late_for(monkeypatch):
    # 3.5 sample periods late at x40: applied from the fourth sample after the frame's end
    delays, _ = _run(monkeypatch, 40.0, latency=3.5 * DT / 40.0, cost=0.0)
    assert set(delays) == {4}


def test_an_overloaded_plant_does_not_charge_its_lateness_to_the_controller(monkeypatch):
    # each sample costs twice its due time at x40: frames go out late, commands still apply
    # at the sample after the frame they answer, as for a plant on time
    delays, late = _run(monkeypatch, 40.0, latency=0.2 * DT / 40.0, cost=2 * DT / 40.0)
    assert max(late) > 0.01 and set(delays) == {1}
