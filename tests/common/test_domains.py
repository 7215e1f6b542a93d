"""domains: a run's own ROS domain, held with a lock file; no ROS."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from boom_roll_common.domains import AUTO_DOMAINS, DomainError, DomainLease, reserve_domain


def test_the_auto_range_keeps_clear_of_the_tests_domains() -> None:
    # tests/conftest.py: 100 + 10 per xdist worker (+ offsets 1-9), a developer's graph 0-99.
    assert AUTO_DOMAINS.start >= 150 and AUTO_DOMAINS.stop - 1 <= 232


def test_two_leases_get_two_domains_and_a_released_one_is_free_again(tmp_path: Path) -> None:
    first = reserve_domain(range(160, 163), tmp_path)
    second = reserve_domain(range(160, 163), tmp_path)
    assert (first.domain_id, second.domain_id) == (160, 161)
    assert first.reserved and first.path == tmp_path / '160.lock'
    first.release()
    with reserve_domain(range(160, 163), tmp_path) as again:
        assert again.domain_id == 160
    second.release()


def test_a_domain_held_by_another_process_is_skipped(tmp_path: Path) -> None:
    holder = subprocess.Popen(
        [sys.executable, '-c', 'import sys; from pathlib import Path; '
         'from boom_roll_common.domains import reserve_domain; '
         f'lease = reserve_domain([170], Path({str(tmp_path)!r})); print("held", flush=True); '
         'sys.stdin.read()'],
        stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout is not None and holder.stdout.readline().strip() == 'held'
        with reserve_domain([170, 171], tmp_path) as lease:
            assert lease.domain_id == 171
        with pytest.raises(DomainError, match=r'ROS domain 170: held by other runs \(lock files in '):
            reserve_domain([170], tmp_path)
    finally:
        holder.communicate('', timeout=10)
    with reserve_domain([170], tmp_path) as lease:  # gone with its process
        assert lease.domain_id == 170


def test_every_domain_held_is_an_error_naming_the_range(tmp_path: Path) -> None:
    leases = [reserve_domain(range(180, 182), tmp_path) for _ in range(2)]
    with pytest.raises(DomainError, match=r'ROS domain 180-181: held by other runs'):
        reserve_domain(range(180, 182), tmp_path)
    for lease in leases:
        lease.release()


def test_an_id_out_of_range_is_refused(tmp_path: Path) -> None:
    with pytest.raises(DomainError, match=r'ROS domain id 233: must be in \[0, 232\]'):
        reserve_domain([233], tmp_path)


def test_an_unlocked_lease_is_the_domain_as_given() -> None:
    lease = DomainLease.unlocked(7)
    assert (lease.domain_id, lease.reserved) == (7, False)
    lease.release()
