"""A ROS domain of its own for one run: a free domain id, held with an exclusive lock file.

Two graphs in one ROS domain mix silently (each controller sees the other's samples, /clock
jumps between two sims). A bench therefore picks a domain id no other bench holds: it takes
`fcntl.flock` on `<lock dir>/<id>.lock` for the run, so the lock goes with the process even
on SIGKILL. The lock dir is machine-wide (/tmp/boom_roll_domains, or $BOOM_ROLL_DOMAIN_LOCKS)
because DDS domains are machine-wide, whoever runs the graph. The range keeps clear of the
tests' domains (tests/support/ros.py: from 100 by default, 22 for a run, each worker holding
its own domains' lock files here too) and of a developer's 0-99.
No ROS here: the caller passes the id to rclpy.init(domain_id=...).
"""
from __future__ import annotations

import fcntl
import os
from collections.abc import Iterable
from pathlib import Path
from types import TracebackType

AUTO_DOMAINS = range(150, 231)  # the ids a run may reserve by itself
MAX_DOMAIN_ID = 232  # Fast DDS: ports of higher ids overflow
LOCK_DIR = Path('/tmp/boom_roll_domains')
LOCK_DIR_ENV = 'BOOM_ROLL_DOMAIN_LOCKS'


class DomainError(RuntimeError):
    """No domain could be reserved; the message says which and why."""


def lock_dir() -> Path:
    return Path(os.environ.get(LOCK_DIR_ENV) or LOCK_DIR)


class DomainLease:
    """A reserved domain id (`domain_id`); `release()` (or leaving the `with`) frees it.
    `path` is the lock file, None for a domain taken as it is (`unlocked`)."""

    def __init__(self, domain_id: int, path: Path | None, fd: int | None) -> None:
        self.domain_id, self.path, self._fd = domain_id, path, fd

    @classmethod
    def unlocked(cls, domain_id: int) -> DomainLease:
        """The domain as given (ROS_DOMAIN_ID), without a reservation."""
        return cls(domain_id, None, None)

    @property
    def reserved(self) -> bool:
        return self.path is not None

    @property
    def pass_fds(self) -> tuple[int, ...]:
        """The lock's descriptor for `subprocess.Popen(pass_fds=...)`: a child that runs the
        graph in this domain then holds the lock as long as it runs, though this process end
        first (a flock lasts while any process holds the descriptor). () when unlocked."""
        return () if self._fd is None else (self._fd,)

    def release(self) -> None:
        fd, self._fd = self._fd, None
        if fd is not None:
            os.close(fd)  # closing the descriptor drops the flock

    def __enter__(self) -> DomainLease:
        return self

    def __exit__(self, kind: type[BaseException] | None, value: BaseException | None,
                 traceback: TracebackType | None) -> None:
        self.release()

    def __repr__(self) -> str:
        return f'DomainLease({self.domain_id}, {self.path})'


def _try_lock(directory: Path, domain_id: int) -> DomainLease | None:
    path = directory / f'{domain_id}.lock'
    try:
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o666)
    except PermissionError:  # another user's lock file: flock works on a read-only one too
        fd = os.open(path, os.O_RDONLY)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        os.close(fd)
        return None
    except BaseException:
        os.close(fd)
        raise
    return DomainLease(domain_id, path, fd)


def reserve_domain(candidates: Iterable[int] = AUTO_DOMAINS,
                   directory: Path | None = None) -> DomainLease:
    """The first of `candidates` no other process holds, locked until released.
    DomainError when every one is held or the lock dir cannot be made."""
    directory = lock_dir() if directory is None else directory
    ids = list(candidates)
    for domain_id in ids:
        if not 0 <= domain_id <= MAX_DOMAIN_ID:
            raise DomainError(f'ROS domain id {domain_id}: must be in [0, {MAX_DOMAIN_ID}]')
    try:
        directory.mkdir(parents=True, exist_ok=True)
        if directory == LOCK_DIR:
            os.chmod(directory, 0o1777)  # shared by every user, like /tmp
    except PermissionError:
        pass  # made by another user: its mode is theirs; opening the files will tell
    except OSError as error:
        raise DomainError(f'ROS domain lock dir {directory}: {error}') from None
    for domain_id in ids:
        try:
            lease = _try_lock(directory, domain_id)
        except OSError as error:
            raise DomainError(f'ROS domain lock {directory / f"{domain_id}.lock"}: {error}') from None
        if lease is not None:
            return lease
    span = f'{ids[0]}-{ids[-1]}' if len(ids) > 1 else str(ids[0]) if ids else '(none)'
    raise DomainError(f'ROS domain {span}: held by other runs (lock files in {directory})')
