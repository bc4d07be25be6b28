"""Login throttling (issue 15): back-off per user name and per client, a bounded number of
password hashes at once, and failed logins audited in bounded volume.

Without it 40 parallel logins with a known name cost ≈ 2.5 GiB (argon2id holds 64 MiB each)
and every CPU, beside the 1 kHz loop, and each failure wrote an audit row.

- **Back-off.** Each key (the user name, lower-cased; the client's address) counts its failures;
  beyond its free ones every further failure doubles the wait before the next attempt, from
  BASE_DELAY_S up to a cap, MAX_DELAY_S unless the setting `login_max_wait_s` says otherwise
  (OWASP Authentication Cheat Sheet: exponential back-off rather than a lockout an attacker
  could impose). A failure that starts a wait is answered 401 with
  Retry-After; an attempt inside the wait is answered 429 with Retry-After and costs no hash
  (attempts already hashing when a wait starts end later and lengthen it: their 401s say so).
  A success clears both keys; a key forgotten after FORGET_S without failure. At most MAX_KEYS
  keys are kept (the oldest go first): bounded memory.
- **Hash slots.** At most HASH_SLOTS password hashes run at once; an attempt that finds none
  free within SLOT_WAIT_S is answered 429 too.
- **Audit.** A key's 1st, 2nd, 4th, 8th … failure is audited (with the count), not every one:
  N failures write log2(N) + 1 rows.
"""

from __future__ import annotations

import collections
import math
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass

# assumption: a person mistypes a password a few times; a lab's clients behind one address
# (a proxy, a shared PC) fail more often together
FREE_FAILURES_USER = 3
FREE_FAILURES_CLIENT = 10
BASE_DELAY_S = 1.0
MAX_DELAY_S = 300.0  # assumption: 5 min: an attacker gets ≈ 300 guesses a day per key
FORGET_S = 3600.0
MAX_KEYS = 10_000  # ≈ 1 MB of state
# assumption: the machine has 2 cores and the loop needs one; argon2id takes 64 MiB and ≈ 50 ms
HASH_SLOTS = 2
SLOT_WAIT_S = 1.0


class TooManyAttemptsError(Exception):
    """Refused before any hash: try again after `retry_after_s`."""

    def __init__(self, retry_after_s: float, why: str) -> None:
        super().__init__(why)
        self.retry_after_s = retry_after_s


@dataclass
class _Record:
    failures: int = 0
    blocked_until: float = 0.0
    last: float = 0.0


class LoginThrottle:
    """The state of every key (module docstring); thread-safe."""

    def __init__(
        self, clock: Callable[[], float] = time.monotonic, max_delay_s: float = MAX_DELAY_S
    ) -> None:
        self._clock = clock
        self._max_delay_s = max_delay_s
        self._lock = threading.Lock()
        self._records: collections.OrderedDict[tuple[str, str], _Record] = collections.OrderedDict()
        self._slots = threading.BoundedSemaphore(HASH_SLOTS)

    def __len__(self) -> int:
        """The keys held (bounded by MAX_KEYS)."""
        return len(self._records)

    def wait_s(self, username: str, client: str) -> float:
        """The wait either key is under now (0 when none)."""
        now = self._clock()
        with self._lock:
            records = [self._records.get(k) for k in _keys(username, client)]
        return max([r.blocked_until - now for r in records if r is not None] + [0.0])

    def check(self, username: str, client: str) -> None:
        """Raise TooManyAttemptsError while either key must wait."""
        wait = self.wait_s(username, client)
        if wait > 0.0:
            raise TooManyAttemptsError(wait, "Too many failed logins: wait before the next.")

    @contextmanager
    def hash_slot(self) -> Iterator[None]:
        """One of the HASH_SLOTS, or TooManyAttemptsError after SLOT_WAIT_S."""
        if not self._slots.acquire(timeout=SLOT_WAIT_S):
            raise TooManyAttemptsError(SLOT_WAIT_S, "Too many logins at once: try again.")
        try:
            yield
        finally:
            self._slots.release()

    def failed(self, username: str, client: str) -> list[tuple[str, int]]:
        """Count a failure on both keys; the (key, count) pairs to audit now."""
        now = self._clock()
        audit = []
        with self._lock:
            self._forget(now)
            for key, free in zip(
                _keys(username, client), (FREE_FAILURES_USER, FREE_FAILURES_CLIENT), strict=True
            ):
                record = self._records.pop(key, None) or _Record()
                record.failures += 1
                record.last = now
                if record.failures > free:
                    record.blocked_until = now + backoff_s(
                        record.failures - free, self._max_delay_s
                    )
                self._records[key] = record  # newest last
                if record.failures & (record.failures - 1) == 0:  # 1, 2, 4, 8, …
                    audit.append((f"{key[0]}:{key[1]}", record.failures))
            while len(self._records) > MAX_KEYS:
                self._records.popitem(last=False)
        return audit

    def succeeded(self, username: str, client: str) -> None:
        with self._lock:
            for key in _keys(username, client):
                self._records.pop(key, None)

    def _forget(self, now: float) -> None:
        while self._records:
            key, record = next(iter(self._records.items()))
            if now - record.last < FORGET_S:
                return
            del self._records[key]


def backoff_s(excess: int, max_delay_s: float = MAX_DELAY_S) -> float:
    """The wait after the `excess`-th failure beyond the free ones: BASE·2^(excess − 1), capped."""
    return min(BASE_DELAY_S * math.pow(2.0, min(excess - 1, 30)), max_delay_s)


def _keys(username: str, client: str) -> tuple[tuple[str, str], tuple[str, str]]:
    return ("user", username.lower()), ("client", client)
