"""The command-line tools' service calls survive a lost response."""

import time

import pytest
from mpd_rig.cli.ros_client import ask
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
