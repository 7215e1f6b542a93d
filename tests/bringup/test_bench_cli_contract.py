"""The programs' exit contract for bad input and short runs: rc 2 with one line naming the
option, never a traceback; a run too short for the metrics gives n/a, not an exception."""
from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from boom_roll_bringup.bench_cli import build_parser, configs_from_args, main
from boom_roll_sim import batch_cli
from boom_roll_sim.metrics import ma5, study_metrics
from boom_roll_sim.series_io import SeriesBuilder


def test_a_set_range_error_names_set_not_the_preset(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(['--set', 'hold_time=99']) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert err[0].startswith("bench: --set: parameter 'hold_time' = 99.0 out of range: allowed [0, 10]")
    assert '.yaml' not in err[0]


def test_compare_of_one_style_twice_gives_each_run_its_bag(tmp_path: Path) -> None:
    opts = build_parser().parse_args(['--compare', '5,5,constant', '--bag', str(tmp_path / 'cmp')])
    assert [c.bag.name for c in configs_from_args(opts)] == ['cmp_5', 'cmp_5_2', 'cmp_constant']


def test_an_existing_bag_is_refused_before_any_run(tmp_path: Path,
                                                   capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / 'cmp' / 'cmp_5_2').mkdir(parents=True)
    with pytest.raises(SystemExit) as exit_info:
        main(['--compare', '5,5', '--bag', str(tmp_path / 'cmp')])
    assert exit_info.value.code == 2
    assert 'bench: error: --bag ' in capsys.readouterr().err
    assert not (tmp_path / 'cmp' / 'cmp_5').exists()


def test_ros_domain_env_on_a_domain_another_bench_holds_is_refused_naming_it(
        monkeypatch: pytest.MonkeyPatch, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from boom_roll_common.domains import LOCK_DIR_ENV, reserve_domain

    monkeypatch.setenv(LOCK_DIR_ENV, str(tmp_path))
    monkeypatch.setenv('ROS_DOMAIN_ID', '77')
    with reserve_domain([77]):  # the other bench's lease, as run_bench takes it
        assert main(['--ros-domain', 'env', '--duration', '0.5']) == 2
    err = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    assert err == [f'bench: --ros-domain env: ROS domain 77: held by other runs (lock files in {tmp_path}); '
                   '--ros-domain auto takes a free one']
    with reserve_domain([77]) as lease:  # the refused bench left no lock behind
        assert lease.domain_id == 77


def test_ros_domain_env_on_a_test_workers_domain_is_refused(monkeypatch: pytest.MonkeyPatch,
                                                             capsys: pytest.CaptureFixture[str]) -> None:
    pytest.importorskip('rclpy')  # without ROS the session holds no domain (conftest)
    from support.ros import WORKER_DOMAIN_ID

    monkeypatch.setenv('ROS_DOMAIN_ID', str(WORKER_DOMAIN_ID))  # this worker's, held for its session
    assert main(['--ros-domain', 'env', '--duration', '0.5']) == 2
    err = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    assert len(err) == 1 and err[0].startswith(
        f'bench: --ros-domain env: ROS domain {WORKER_DOMAIN_ID}: held by other runs (lock files in '), err


@pytest.mark.parametrize('argv,match', [
    (['--duration', '0'], r'BenchConfig\.duration = 0\.0: must be None .* > 0'),
    (['--duration', '-1'], r'BenchConfig\.duration = -1\.0'),
])
def test_a_bad_duration_is_refused(argv: list[str], match: str,
                                   capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exit_info:
        main(argv)
    assert exit_info.value.code == 2
    assert re.search(match, capsys.readouterr().err)


@pytest.mark.parametrize('n', [0, 1, 2, 4, 5, 9])
def test_ma5_keeps_the_length_of_short_inputs(n: int) -> None:
    x = np.arange(n, dtype=float)
    out = ma5(x)
    assert out.shape == (n,)
    if n >= 3:
        assert out[n // 2] == pytest.approx(np.mean(x[max(0, n // 2 - 2):n // 2 + 3]))


def test_metrics_of_a_series_with_no_heights_are_nan_not_an_exception() -> None:
    series = SeriesBuilder().series()
    assert series.heights.shape[0] == 0
    metrics = study_metrics(series, (0.0, 0.02))
    assert np.isnan(metrics['std_boom_roll_rad'])


def test_sim_batch_of_a_run_shorter_than_the_metrics_filter(capsys: pytest.CaptureFixture[str]) -> None:
    assert batch_cli.main(['-s', 'sine_3.5deg_4s', '--duration', '0.05', '--no-progress']) == 0
    assert 'n/a' in capsys.readouterr().out


@pytest.mark.parametrize('argv,match', [
    (['--ros-domain', 'lan'], r"argument --ros-domain: 'lan': must be auto, env or a domain id in \[0, 232\]"),
    (['--ros-domain', '300'], r"argument --ros-domain: '300': must be auto, env"),
])
def test_a_bad_ros_domain_is_refused(argv: list[str], match: str,
                                     capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exit_info:
        main(argv)
    assert exit_info.value.code == 2
    assert re.search(match, capsys.readouterr().err)


def test_the_cli_passes_the_ros_domain_on() -> None:
    for text, value in (('auto', 'auto'), ('env', 'env'), ('42', 42)):
        opts = build_parser().parse_args(['--ros-domain', text])
        assert configs_from_args(opts)[0].ros_domain == value


def test_ros_domain_env_with_a_bad_ros_domain_id_names_it(monkeypatch: pytest.MonkeyPatch,
                                                        capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.setenv('ROS_DOMAIN_ID', 'seven')
    assert main(['--ros-domain', 'env']) == 2
    assert "bench: --ros-domain env: ROS_DOMAIN_ID='seven' must be an id in [0, 232]" in capsys.readouterr().err


@pytest.mark.parametrize('argv,match', [
    (['--duration', '0'], r'sim_batch: error: --duration 0: must be s of sim time in \(0, 86400\]'),
    (['--duration', '-1'], r'--duration -1: must be'),
    (['--duration', 'nan'], r'--duration nan: must be'),
    (['--duration', '1e9'], r'--duration 1e\+09: must be'),
    (['--seed', '-1'], r'sim_batch: error: --seed -1: must be an integer in \[0, 4294967295\]'),
])
def test_sim_batch_refuses_a_bad_duration_or_seed(argv: list[str], match: str,
                                                  capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exit_info:
        batch_cli.main(['-s', 'sine_3.5deg_4s', '--no-progress', *argv])
    assert exit_info.value.code == 2
    assert re.search(match, capsys.readouterr().err)


def test_a_vehicle_set_range_error_names_set(capsys: pytest.CaptureFixture[str]) -> None:
    from boom_roll_bringup import vehicle

    assert vehicle.main(['--set', 'hold_time=99']) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["vehicle: refusing to start: --set: parameter 'hold_time' = 99.0 out of range: "
                   "allowed [0, 10] s"]
