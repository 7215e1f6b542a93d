"""How much of a run the controller spent in fail-safe, and why (from /controller/status).

A run in fail-safe holds the default current: its metrics look like a quiet run's. Every
program's summary therefore states the fail-safe share and its reasons. No ROS here: the
callers feed the status fields.
"""
from __future__ import annotations


class FailsafeTally:
    """Control ticks in fail-safe, by reason. One entry per status stamp (the last status of
    a tick counts: the controller may publish twice in a tick when a sample changes its
    command)."""

    def __init__(self) -> None:
        self._ticks: dict[int, tuple[bool, str]] = {}

    def add(self, stamp_ns: int, failsafe: bool, reason: str) -> None:
        self._ticks[int(stamp_ns)] = (bool(failsafe), reason.strip() if failsafe else '')

    @property
    def ticks(self) -> int:
        return len(self._ticks)

    @property
    def failsafe_ticks(self) -> int:
        return sum(fs for fs, _ in self._ticks.values())

    @property
    def share(self) -> float:
        """Share of the ticks in fail-safe (0..1; NaN without a status)."""
        return self.failsafe_ticks / self.ticks if self.ticks else float('nan')

    def reasons(self) -> dict[str, int]:
        """Ticks per fail-safe reason, the most frequent first."""
        counts: dict[str, int] = {}
        for failsafe, reason in self._ticks.values():
            if failsafe:
                counts[reason or '(no reason given)'] = counts.get(reason or '(no reason given)', 0) + 1
        return dict(sorted(counts.items(), key=lambda item: -item[1]))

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
