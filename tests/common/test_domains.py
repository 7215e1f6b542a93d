"""domains: a run's own ROS domain, held with a lock file; no ROS."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from boom_roll_common.domains import AUTO_DOMAINS, DomainError, DomainLease, reserve_domain


def test_the_auto_range_keeps_clear_of_the_tests_domains() -> None:
    # support.ros: base (0-128) + 11 per xdist worker, 22 for a run; a developer's graph 0-99.
    from support import ros

    assert AUTO_DOMAINS.start >= 150 and AUTO_DOMAINS.stop - 1 <= 232
    assert ros._AUTO_START == AUTO_DOMAINS.start and ros._MAX_BASE + ros._RUN_SPAN - 1 < AUTO_DOMAINS.start


def test_this_workers_domains_are_held_for_the_session() -> None:
    # conftest's worker_domains_leased: a bench's reservation (or another suite's) cannot take them.
    pytest.importorskip('rclpy')  # without ROS no graph runs and nothing is held
    from support.ros import WORKER_DOMAINS

    for domain_id in (WORKER_DOMAINS.start, WORKER_DOMAINS.stop - 1):
        with pytest.raises(DomainError, match=rf'ROS domain {domain_id}: held by other runs'):
            reserve_domain([domain_id])


def test_a_base_that_reaches_the_benchs_domains_is_refused() -> None:
    done = subprocess.run([sys.executable, '-c', 'import support.ros'], capture_output=True, text=True,
                          timeout=60, cwd=Path(__file__).resolve().parents[1],
                          env={'BOOM_ROLL_TEST_DOMAIN_BASE': '129', 'PATH': '/usr/bin:/bin'})
    assert done.returncode == 1
    assert ("ValueError: BOOM_ROLL_TEST_DOMAIN_BASE=129 must be in [0, 128]: a run takes base..base+21, "
            "and the bench's own domains start at 150") in done.stderr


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


def test_a_child_given_the_lease_holds_the_domain_after_its_parent_lets_go(tmp_path: Path) -> None:
    lease = reserve_domain([190], tmp_path)
    child = subprocess.Popen([sys.executable, '-c', 'import sys; sys.stdin.read()'], stdin=subprocess.PIPE,
                             text=True, pass_fds=lease.pass_fds)
    try:
        lease.release()
        with pytest.raises(DomainError, match=r'ROS domain 190: held by other runs'):
            reserve_domain([190], tmp_path)
    finally:
        child.communicate('', timeout=10)
    reserve_domain([190], tmp_path).release()
    assert DomainLease.unlocked(7).pass_fds == ()
