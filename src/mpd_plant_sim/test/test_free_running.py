"""The free-running driver on a fake wall clock: when frames go out and commands apply."""

import heapq
import math

import pytest
from mpd_plant_sim import free_running
from mpd_plant_sim.frames import FrameEnd, FramePublisher
from mpd_plant_sim.runtime import PlantSample

DT = 0.01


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

    def __init__(self, clock, t0: float, cost: float) -> None:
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
    """Records the alarms raised (``raised``)."""

    def __init__(self) -> None:
        self.alarms = type("Alarms", (), {"active": set()})()
        self.raised: list[str] = []

    def alarm(self, code: str, active: bool, *args, **kwargs) -> None:
        if active:
            self.raised.append(code)


class _Node:
    def __init__(self, clock, scale: float, cost: float) -> None:
        # a watchdog just above the frame period (50 ms wall at x1) plus the latency
        self.cfg = {"time_scale": scale, "command_timeout": 0.07}
        self.runtime = _Runtime(clock, 1.7, cost)
        self.frames = FramePublisher(_RosNode(), DT, 0.05, 0.05)
        self.health = _Health()
        self.ends: list[tuple[int, float]] = []  # (step, wall) of frames ending at a control
        self.published: list[tuple[int, int, float]] = []  # (first, last step, wall): all
        self._first = self.runtime.plant.k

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
        if end is not FrameEnd.OPEN:
            self.published.append((self._first, p.k, self.runtime.clock.now))
            self._first = p.k + 1
        return s, end


class _Controller:
    """A controller on a grid of instants every ``period`` s from the first sample: for each
    instant in a frame (at the first sample at or after it) it sends a command ``latency`` s
    (wall) after the frame went out, announcing its next instant; its u_c encodes the step it
    answers. The plant takes the commands that have arrived when it polls
    (``_Node.poll_commands``), with their arrival."""

    def __init__(self, node: _Node, clock, latency: float, period: float) -> None:
        self.node, self.clock, self.latency, self.period = node, clock, latency, period
        self.origin = node.runtime.plant.t0 + DT  # the first control instant: sample 1
        self.pending: list[tuple[float, int, int]] = []  # (arrival, step, instant)
        self.seen = 0
        self.hiccup = (0, 0.0)  #: (step, s): the first command from that step comes so late
        self.silent_from = 10**9  #: from this step on it sends nothing (a dead controller)

    def poll(self) -> None:
        t0 = self.node.runtime.plant.t0
        for first, last, wall in self.node.published[self.seen:]:
            n = math.ceil((t0 + first * DT - self.origin - 1e-9) / self.period)
            while (step := math.ceil((self.origin + n * self.period - t0) / DT - 1e-9)) <= last:
                extra = 0.0
                if self.hiccup[1] > 0.0 and step >= self.hiccup[0]:
                    extra, self.hiccup = self.hiccup[1], (0, 0.0)
                if step < self.silent_from:
                    heapq.heappush(self.pending, (wall + self.latency + extra, step, n))
                n += 1
        self.seen = len(self.node.published)
        while self.pending and self.pending[0][0] <= self.clock.now:
            at, step, n = heapq.heappop(self.pending)
            self.node.frames.announce(t0 + step * DT, self.origin + (n + 1) * self.period)
            self.node.free_driver.commanded(step / 1e4, self.node.runtime.t, at)


class _Executor:
    """Counts the driver's executor calls; a call with a timeout is a wait (a wake-up at its
    end: no message but the commands, which do not wake the plant, comes)."""

    def __init__(self, clock, plant: _Plant) -> None:
        self.clock, self.plant = clock, plant
        self.calls = self.waits = 0
        self.wait_steps: list[int] = []  # the plant's step at each wait

    def spin_once(self, timeout_sec: float) -> None:
        self.calls += 1
        if timeout_sec > 0.0:
            self.waits += 1
            self.wait_steps.append(self.plant.k)
            self.clock.now += timeout_sec


def _run(wall_clock, scale: float, latency: float, cost: float, steps: int = 2000,
         period: float = 0.05, hiccup: tuple[int, float] = (0, 0.0),
         silent_from: int = 10**9):
    """Sample delays (applied from − answered) of every command, and the lateness of the
    frames that end at a control instant; a controller of ``period`` s, its first command
    from step ``hiccup[0]`` on ``hiccup[1]`` s later than the others, none from step
    ``silent_from`` on."""
    clock = wall_clock
    node = _Node(clock, scale, cost)
    node.free_driver = free_running.FreeRunningDriver(node)
    node.free_driver.anchor()
    controller = _Controller(node, clock, latency, period)
    controller.hiccup, controller.silent_from = hiccup, silent_from
    # as the node starts free-running: the first command (taken in lock-step) has announced
    # the first instant, one period after its own
    node.frames.announce(controller.origin - period, controller.origin)
    node.poll_commands = controller.poll
    executor = _Executor(clock, node.runtime.plant)
    while node.runtime.plant.k < steps:
        node.free_driver.run(executor)
    delays = [k - step for k, step in node.runtime.applied]
    late = [wall - node.free_driver._due_wall(node.runtime.plant.t0 + k * DT, scale)
            for k, wall in node.ends]
    _run.spins_per_frame = executor.calls / len(node.ends)
    _run.wakeups_per_frame = executor.waits / len(node.ends)
    _run.control_frames = len(node.ends)
    _run.alarms = node.health.raised
    _run.wait_steps = executor.wait_steps
    return delays, late


@pytest.mark.parametrize("scale", [1.0, 40.0])
def test_on_time_frames_go_out_when_due_and_commands_apply_at_the_next_sample(wall_clock,
                                                                               scale):
    delays, late = _run(wall_clock, scale, latency=0.2 * DT / scale, cost=0.0)
    assert len(delays) > 300 and set(delays) == {1}
    assert max(abs(x) for x in late) < 1e-9  # each frame out exactly when its end is due
    # one wake-up per frame: the command does not cut the wait short (a wake-up costs CPU,
    # 0.2-0.3 ms on this machine)
    assert _run.wakeups_per_frame == pytest.approx(1.0, abs=0.01)
    assert _run.spins_per_frame == pytest.approx(1.0, abs=0.01)
    # the watchdog counts from the newest command that came, taken before it looks
    assert _run.alarms == []


@pytest.mark.parametrize("period", [0.02, 0.03, 0.045])
def test_a_controller_faster_than_the_frame_or_off_the_sample_grid_is_answered_on_time(
        wall_clock, period):
    # frames end at its instants (every 2 or 3 samples, or 45 ms on the 10 ms grid), each
    # out when due although the command announcing it is taken only when the plant wakes:
    # the plant predicts the instant from the controller's last interval
    delays, late = _run(wall_clock, 1.0, latency=0.2 * DT, cost=0.0, period=period)
    assert _run.control_frames == pytest.approx(20.0 / period, abs=2)  # none skipped
    assert len(delays) > 300 and set(delays) == {1}
    assert max(abs(x) for x in late) < 1e-9
    # an early wake-up where the prediction falls a sample short (off the grid), no more
    assert _run.wakeups_per_frame <= 2.0


def test_a_late_command_misses_the_samples_it_came_too_late_for(wall_clock):
    # 3.5 sample periods late at x40: applied from the fourth sample after the frame's end
    delays, _ = _run(wall_clock, 40.0, latency=3.5 * DT / 40.0, cost=0.0)
    assert set(delays) == {4}


def test_an_overloaded_plant_does_not_charge_its_lateness_to_the_controller(wall_clock):
    # each sample costs twice its due time at x40: frames go out late, commands still apply
    # at the sample after the frame they answer, as for a plant on time
    delays, late = _run(wall_clock, 40.0, latency=0.2 * DT / 40.0, cost=2 * DT / 40.0)
    assert max(late) > 0.01 and set(delays) == {1}


def test_one_late_command_costs_a_late_frame_not_the_rest_of_the_run(wall_clock):
    # a 20 ms controller whose command at step 500 comes 30 ms late: the frames after it end
    # on time again (the prediction catches up by whole intervals), and the plant does not
    # wake at every sample meanwhile
    delays, late = _run(wall_clock, 1.0, latency=0.2 * DT, cost=0.0, period=0.02,
                        hiccup=(500, 0.03))
    assert sum(x > 1e-9 for x in late) <= 2
    assert _run.control_frames >= 20.0 / 0.02 - 3
    assert _run.wakeups_per_frame <= 1.1


def test_a_silent_controller_is_not_predicted_for_long(wall_clock):
    # a 20 ms controller that stops at step 500: after two missed instants the plant waits
    # a whole frame (5 samples) again instead of waking at every sample
    _run(wall_clock, 1.0, latency=0.2 * DT, cost=0.0, period=0.02, silent_from=500)
    waits = [k for k in _run.wait_steps if k > 510]
    assert len(waits) <= 1.05 * (2000 - 510) / 5


def test_a_controller_behind_its_own_period_gets_no_late_frames(wall_clock):
    # a 20 ms controller whose every command comes 25 ms after its frame, after the next
    # instant: the plant waits at that instant for it (as the prediction from the answered
    # sample says) and sends no frame late; it pays with more wake-ups per frame
    delays, late = _run(wall_clock, 1.0, latency=0.025, cost=0.0, period=0.02)
    assert max(late) < 1e-9
    assert _run.wakeups_per_frame <= 3.0  # measured: 2.5
