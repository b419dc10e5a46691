"""The lock-step driver on a fake wall clock: the loop goes back in step after a hold."""

import pytest
from mpd_common.ros.time import from_time_msg, to_time_msg
from mpd_interfaces.msg import ChokeCommand, TopsideFrame
from mpd_plant_sim import lockstep
from mpd_plant_sim.frames import FramePublisher
from mpd_plant_sim.runtime import PlantSample

DT = 0.01
PERIOD = 5  # samples per control period (T = 50 ms)
DROPOUT = (100, 150)  # steps without top-side samples (time and telemetry go on)


class _Publisher:
    def __init__(self, sent: list) -> None:
        self.sent = sent

    def publish(self, msg) -> None:
        self.sent.append(msg)


class _RosNode:
    """Hands FramePublisher publishers that keep what goes out, in order."""

    def __init__(self) -> None:
        self.sent: list = []

    def create_publisher(self, *args) -> _Publisher:
        return _Publisher(self.sent)


class _Runtime:
    """Sample k runs with the u_c commanded last; each integration costs 0.2 ms wall."""

    def __init__(self, clock) -> None:
        self.clock, self.step_index, self.u_c = clock, 0, 0.0
        self.applied: list[tuple[int, int]] = []  # (sample applied from, step answered)

    @property
    def t(self) -> float:
        return self.step_index * DT

    @property
    def topside_lost(self) -> bool:
        return DROPOUT[0] <= self.step_index < DROPOUT[1]

    def command(self, u_c: float) -> None:
        self.u_c = u_c
        self.applied.append((self.step_index, round(u_c * 1e4)))

    def end_step(self) -> None:
        self.step_index += 1
        self.clock.now += 2e-4


class _Health:
    def __init__(self) -> None:
        self.raised: list[str] = []

    def alarm(self, code: str, active: bool, *args, **kwargs) -> None:
        if active:
            self.raised.append(code)


class _Logger:
    def warning(self, *args, **kwargs) -> None:
        pass


class _Node:
    """What the lock-step driver uses of the plant node; commands land in one slot, the
    newest winning, as in PlantNode._on_command."""

    def __init__(self, clock) -> None:
        self.cfg = {"time_scale": 5.0, "command_timeout": 3.0, "start_timeout": 3.0,
                    "lockstep_timeout": 60.0, "observer_max_lag": 2000,
                    "observer_silence": 10.0}
        self.runtime = _Runtime(clock)
        self.ros = _RosNode()
        self.frames = FramePublisher(self.ros, DT, 0.05, 0.05)
        self.health = _Health()
        self.pacer = type("Pacer", (), {"lagging": lambda *args: None})()
        self.command: ChokeCommand | None = None

    def get_logger(self) -> _Logger:
        return _Logger()

    def pause_due(self) -> bool:
        return False

    def finish_if_done(self) -> None:
        pass

    def publish_status(self) -> None:
        pass

    def take_sample(self):
        rt = self.runtime
        s = PlantSample(rt.step_index, rt.t, (0.0,) * 6, 0.0, 0.0, (), ())
        return s, self.frames.add(s, rt.u_c, rt.topside_lost)

    def peek_command(self) -> ChokeCommand | None:
        return self.command

    def take_command(self) -> ChokeCommand | None:
        cmd, self.command = self.command, None
        return cmd

    def apply_command(self, msg: ChokeCommand) -> None:
        self.runtime.command(msg.u_c)
        self.frames.announce(from_time_msg(msg.header.stamp), from_time_msg(msg.next_stamp))


class _Controller:
    """Answers every control instant (every PERIOD-th step) of each top-side frame, as the
    controller node does, ``latency`` s (wall) after the frame went out; its u_c encodes the
    step it answers. The executor delivers what has arrived."""

    def __init__(self, node: _Node, clock, latency: float, ahead: int = PERIOD) -> None:
        self.node, self.clock, self.latency, self.ahead = node, clock, latency, ahead
        self.pending: list[tuple[float, ChokeCommand]] = []
        self.seen = 0

    def spin_once(self, timeout_sec: float) -> None:
        sent = self.node.ros.sent
        for frame in sent[self.seen:]:
            if isinstance(frame, TopsideFrame):
                for step in frame.step:
                    if step % PERIOD == 0:
                        self.pending.append((self.clock.now + self.latency,
                                             self._answer(step, self.ahead)))
        self.seen = len(sent)
        self.clock.now += timeout_sec
        while self.pending and self.pending[0][0] <= self.clock.now:
            self.node.command = self.pending.pop(0)[1]

    @staticmethod
    def _answer(step: int, ahead: int) -> ChokeCommand:
        """The command for ``step``, announcing the instant ``ahead`` steps later."""
        cmd = ChokeCommand()
        cmd.header.stamp = to_time_msg(step * DT)
        cmd.step = step
        cmd.u_c = step / 1e4
        cmd.next_stamp = to_time_msg((step + ahead) * DT)
        return cmd


@pytest.mark.parametrize(("latency", "ahead"), [(0.001, PERIOD), (0.016, PERIOD), (0.001, 0)])
def test_after_a_topside_dropout_every_control_instant_is_answered_again(wall_clock, latency,
                                                                          ahead):
    """0.016 s: the command that ends the hold (answering step 150) comes 8 held samples
    later (2 ms each at x5), when the instant it announces (155) has passed. ahead 0: a
    controller that announces its own instant (next_stamp = stamp) is awaited a frame_period
    (here its period) after each command."""
    clock = wall_clock
    node = _Node(clock)
    driver = lockstep.LockstepDriver(node)
    executor = _Controller(node, clock, latency, ahead)
    while node.runtime.step_index < 400:
        driver.run_frame(executor)
    applied = node.runtime.applied
    assert driver.held_from is None and node.health.raised == []
    answered = {step for _, step in applied}
    # every instant before the dropout and after the first frames back is answered ...
    assert set(range(0, DROPOUT[0], PERIOD)) <= answered
    assert set(range(DROPOUT[1] + 2 * PERIOD, 400, PERIOD)) <= answered
    # ... in step again: applied from the sample it answers, as offline
    back = [(k, step) for k, step in applied if step >= DROPOUT[1] + 3 * PERIOD]
    assert back and all(k == step for k, step in back)
