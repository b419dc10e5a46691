"""The command-line tools' service calls survive a lost response."""

import time

import pytest
from mpd_rig.cli.ros_client import ask, set_parameters
from rclpy.task import Future


class Idle:
    """An executor with nothing to dispatch."""

    def spin_once(self, timeout_sec: float) -> None:
        time.sleep(timeout_sec)


def service(answers: list):
    """A send() whose n-th request is answered with answers[n], or lost where it is None."""
    sent = []

    def send() -> Future:
        future = Future()
        if len(sent) < len(answers) and answers[len(sent)] is not None:
            future.set_result(answers[len(sent)])
        sent.append(future)
        return future

    return send, sent


def test_a_lost_response_is_asked_for_again():
    send, sent = service([None, None, "answer"])
    assert ask(Idle(), send, timeout=5.0, what="plant", resend=0.05) == "answer"
    assert len(sent) == 3


def test_an_answered_request_is_sent_once():
    send, sent = service(["answer"])
    assert ask(Idle(), send, timeout=5.0, what="plant") == "answer"
    assert len(sent) == 1


def test_a_late_answer_to_an_earlier_request_counts():
    send, sent = service([None])
    start = time.monotonic()

    class Answering(Idle):
        def spin_once(self, timeout_sec: float) -> None:
            super().spin_once(timeout_sec)
            if len(sent) == 2 and not sent[0].done():
                sent[0].set_result("first")

    assert ask(Answering(), send, timeout=5.0, what="plant", resend=0.05) == "first"
    assert time.monotonic() - start < 1.0


def test_no_answer_is_a_timeout_naming_the_node():
    send, sent = service([])
    start = time.monotonic()
    with pytest.raises(TimeoutError, match="no answer from plant within 0.5 s"):
        ask(Idle(), send, timeout=0.5, what="plant", resend=0.1)
    assert 0.5 <= time.monotonic() - start < 1.5
    assert 2 <= len(sent) <= 4  # resent at 0.1, 0.3 (doubling), not in a busy loop


class SlowService:
    """A parameter client whose set is answered ``delay`` s after it was sent, and whose
    first ``lost_probes`` empty sets (the probe of the set service's responses) are lost."""

    def __init__(self, delay: float, lost_probes: int = 0) -> None:
        self.delay = delay
        self.lost_probes = lost_probes
        self.probes: list[Future] = []
        self.sets: list[tuple[float, Future]] = []

    def set_parameters(self, parameters) -> Future:
        if not parameters:
            self.probes.append(Future())
            if len(self.probes) > self.lost_probes:
                self.probes[-1].set_result(type("Result", (), {"results": []})())
            return self.probes[-1]
        assert self.probes and self.probes[-1].done(), "a set before its probe was answered"
        self.sets.append((time.monotonic(), Future()))
        return self.sets[-1][1]


class Answering(Idle):
    def __init__(self, service: SlowService) -> None:
        self.service = service

    def spin_once(self, timeout_sec: float) -> None:
        super().spin_once(min(timeout_sec, 0.01))
        for sent, future in self.service.sets:
            if not future.done() and time.monotonic() - sent >= self.service.delay:
                future.set_result(type("Result", (), {"results": ["done"]})())

    def spin_until_future_complete(self, future: Future, timeout_sec: float) -> None:
        end = time.monotonic() + timeout_sec
        while not future.done() and time.monotonic() < end:
            self.spin_once(0.01)


PAUSED = [type("Parameter", (), {"name": "paused"})()]


def test_a_set_is_sent_once_even_when_its_answer_is_slow():
    # a set is not idempotent (the estimator's reset, a one-shot pause_at): never resent
    service = SlowService(delay=2.5)
    assert set_parameters(Answering(service), service, PAUSED, 10.0, "plant") == ["done"]
    assert len(service.sets) == 1


def test_the_set_services_own_responses_are_probed_until_one_arrives():
    # a response path matched late loses the answer: the empty probe is sent again, the
    # set only once the probe's answer has come, and once
    service = SlowService(delay=0.0, lost_probes=2)
    start = time.monotonic()
    assert set_parameters(Answering(service), service, PAUSED, 30.0, "plant") == ["done"]
    assert len(service.probes) == 3 and len(service.sets) == 1
    assert time.monotonic() - start < 10.0  # resent at 2 s, 6 s (doubling)


def test_an_unanswered_set_is_a_timeout():
    service = SlowService(delay=60.0)
    with pytest.raises(TimeoutError, match="no answer from plant within 0.5 s"):
        set_parameters(Answering(service), service, PAUSED, 0.5, "plant")
    assert len(service.sets) == 1
