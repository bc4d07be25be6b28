"""Login throttling (issue 15) on a clock of its own: the back-off per key, its cap, a success
clearing it, bounded audit rows and memory, the hash slots."""

from __future__ import annotations

import threading

import pytest

from trackbench.service import logins
from trackbench.service.logins import (
    BASE_DELAY_S,
    FREE_FAILURES_CLIENT,
    FREE_FAILURES_USER,
    MAX_DELAY_S,
    LoginThrottle,
    TooManyAttemptsError,
    backoff_s,
)


class Clock:
    def __init__(self) -> None:
        self.now = 1000.0

    def __call__(self) -> float:
        return self.now


def test_the_back_off_doubles_from_its_base_to_its_cap():
    assert [backoff_s(n) for n in (1, 2, 3, 4)] == [BASE_DELAY_S * f for f in (1, 2, 4, 8)]
    assert backoff_s(10_000) == MAX_DELAY_S


def test_a_throttle_with_a_lower_cap_never_waits_longer():
    """The cap is a setting (`login_max_wait_s`); a key failing on and on waits at most it."""
    clock = Clock()
    throttle = LoginThrottle(clock, max_delay_s=8.0)
    waits = []
    for _ in range(FREE_FAILURES_USER + 8):
        throttle.failed("ana", "10.0.0.1")
        waits.append(throttle.wait_s("ana", "10.0.0.1"))
    assert max(waits) == 8.0 and waits[-1] == 8.0, waits


def test_a_user_waits_after_the_free_failures_and_even_the_right_password_waits():
    clock = Clock()
    throttle = LoginThrottle(clock)
    for _ in range(FREE_FAILURES_USER):
        throttle.check("Ana", "10.0.0.1")
        throttle.failed("ana", "10.0.0.1")
    throttle.check("ana", "10.0.0.2")  # the free failures cost no wait
    throttle.failed("ana", "10.0.0.2")  # the first beyond: BASE_DELAY_S
    with pytest.raises(TooManyAttemptsError) as refused:
        throttle.check("ANA", "10.0.0.3")  # from anywhere, in any case
    assert refused.value.retry_after_s == pytest.approx(BASE_DELAY_S)
    clock.now += BASE_DELAY_S
    throttle.check("ana", "10.0.0.3")
    throttle.failed("ana", "10.0.0.3")
    clock.now += BASE_DELAY_S  # the next wait is twice as long
    with pytest.raises(TooManyAttemptsError):
        throttle.check("ana", "10.0.0.3")
    clock.now += BASE_DELAY_S
    throttle.check("ana", "10.0.0.3")
    throttle.succeeded("ana", "10.0.0.3")
    throttle.failed("ana", "10.0.0.3")
    throttle.check("ana", "10.0.0.3")  # a success starts the count again


def test_a_failure_ending_inside_a_wait_lengthens_it_and_the_wait_reads_so():
    """Attempts already hashing when the wait starts end later (200 parallel logins in CI):
    the wait a 429 gave is then too short, and the last failure's own wait is the one to keep."""
    clock = Clock()
    throttle = LoginThrottle(clock)
    for _ in range(FREE_FAILURES_USER + 1):
        throttle.failed("ana", "10.0.0.1")
    with pytest.raises(TooManyAttemptsError) as refused:
        throttle.check("ana", "10.0.0.1")
    clock.now += 0.5
    throttle.failed("ana", "10.0.0.1")  # checked before the wait began, hashed until now
    assert throttle.wait_s("ana", "10.0.0.1") == pytest.approx(2 * BASE_DELAY_S)
    clock.now += refused.value.retry_after_s
    with pytest.raises(TooManyAttemptsError):
        throttle.check("ana", "10.0.0.1")  # the 429's wait alone was not enough
    assert throttle.wait_s("ana", "10.0.0.2") == pytest.approx(BASE_DELAY_S)  # the user key
    assert throttle.wait_s("bob", "10.0.0.2") == 0.0


def test_a_client_guessing_many_names_waits_too():
    clock = Clock()
    throttle = LoginThrottle(clock)
    for i in range(FREE_FAILURES_CLIENT + 1):
        throttle.check(f"user{i}", "10.0.0.9")
        throttle.failed(f"user{i}", "10.0.0.9")
    with pytest.raises(TooManyAttemptsError):
        throttle.check("someone-else", "10.0.0.9")
    throttle.check("someone-else", "10.0.0.10")


def test_failures_are_audited_at_powers_of_two_only():
    clock = Clock()
    throttle = LoginThrottle(clock)
    audited = []
    for _ in range(100):
        audited += throttle.failed("ana", "10.0.0.1")
    users = [n for key, n in audited if key == "user:ana"]
    assert users == [1, 2, 4, 8, 16, 32, 64]  # 100 failures, 7 rows
    assert [n for key, n in audited if key == "client:10.0.0.1"] == users


def test_the_state_is_bounded_and_forgets(monkeypatch):
    monkeypatch.setattr(logins, "MAX_KEYS", 50)
    clock = Clock()
    throttle = LoginThrottle(clock)
    for i in range(200):
        throttle.failed(f"user{i}", f"10.0.{i}.1")
    assert len(throttle) == 50
    clock.now += logins.FORGET_S
    throttle.failed("late", "10.9.9.9")
    assert len(throttle) == 2


def test_hashes_beyond_the_slots_are_refused_after_a_wait(monkeypatch):
    monkeypatch.setattr(logins, "SLOT_WAIT_S", 0.05)
    throttle = LoginThrottle()
    held, release = threading.Barrier(logins.HASH_SLOTS + 1), threading.Event()

    def hold() -> None:
        with throttle.hash_slot():
            held.wait()
            release.wait()

    threads = [threading.Thread(target=hold) for _ in range(logins.HASH_SLOTS)]
    for t in threads:
        t.start()
    held.wait()
    with pytest.raises(TooManyAttemptsError, match="at once"), throttle.hash_slot():
        pass
    release.set()
    for t in threads:
        t.join()
    with throttle.hash_slot():  # free again
        pass
