"""Fixtures of the driver tests: a fake wall clock in place of ``time.monotonic``."""

import pytest
from mpd_plant_sim import free_running, lockstep


class FakeClock:
    """The wall clock the drivers read (``time.monotonic``), advanced by the test's fakes."""

    def __init__(self) -> None:
        self.now = 100.0

    def monotonic(self) -> float:
        return self.now


@pytest.fixture
def wall_clock(monkeypatch) -> FakeClock:
    """A fake wall clock that both drivers read; no shutdown is requested."""
    clock = FakeClock()
    for module in (free_running, lockstep):
        monkeypatch.setattr(module, "time", clock)
        monkeypatch.setattr(module, "shutdown_requested", lambda: False)
    return clock
