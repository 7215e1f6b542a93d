"""How much of a run the controller spent in fail-safe, and why (from /controller/status).

A run in fail-safe holds the default current: its metrics look like a quiet run's. Every
program's summary therefore states the fail-safe share and its reasons. No ROS here: the
callers feed the status fields.
"""
from __future__ import annotations


class FailsafeTally:
    """Control ticks in fail-safe, by reason, in constant memory (a vehicle runs for hours).

    One tick per status stamp: the controller may publish twice in a tick when a sample
    changes its command, and the last status of the tick is the one that counts."""

    def __init__(self) -> None:
        self._ticks = 0
        self._counts: dict[str, int] = {}  # reason -> ticks in fail-safe
        self._last_stamp: int | None = None
        self._last: tuple[bool, str] = (False, '')

    def add(self, stamp_ns: int, failsafe: bool, reason: str) -> None:
        if stamp_ns != self._last_stamp:
            self._commit()
            self._last_stamp = int(stamp_ns)
        self._last = (bool(failsafe), (reason.strip() or '(no reason given)') if failsafe else '')

    def _commit(self) -> None:
        if self._last_stamp is None:
            return
        self._ticks += 1
        failsafe, reason = self._last
        if failsafe:
            self._counts[reason] = self._counts.get(reason, 0) + 1

    def _totals(self) -> tuple[int, dict[str, int]]:
        """(ticks, ticks per reason) with the latest tick in."""
        counts = dict(self._counts)
        ticks = self._ticks + (self._last_stamp is not None)
        if self._last_stamp is not None and self._last[0]:
            counts[self._last[1]] = counts.get(self._last[1], 0) + 1
        return ticks, counts

    @property
    def ticks(self) -> int:
        return self._totals()[0]

    @property
    def failsafe_ticks(self) -> int:
        return sum(self._totals()[1].values())

    @property
    def share(self) -> float:
        """Share of the ticks in fail-safe (0..1; NaN without a status)."""
        return self.failsafe_ticks / self.ticks if self.ticks else float('nan')

    def reasons(self) -> dict[str, int]:
        """Ticks per fail-safe reason, the most frequent first."""
        return dict(sorted(self._totals()[1].items(), key=lambda item: -item[1]))

    def summary(self) -> str:
        """One line: 'fail-safe 0.0 % of the run (0 of 200 ticks)' plus the reasons, if any."""
        if not self.ticks:
            return 'fail-safe: unknown (no /controller/status received)'
        line = (f'fail-safe {self.share * 100:.1f} % of the run '
                f'({self.failsafe_ticks} of {self.ticks} ticks)')
        reasons = self.reasons()
        if reasons:
            line += ': ' + '; '.join(f'{reason} ({n} ticks)' for reason, n in reasons.items())
        return line
