"""`validate`: the model against a field bag, as the study validated its model.

The bag's chassis roll (recorded by `vehicle`: /chassis/state, /boom/state, /boom/heights)
becomes a simulator drive file (10 Hz CSV, t and chassis_roll in rad); the simulator replays
it closed loop with the given controller settings; then for chassis roll, boom roll, R2 height
and the two roll rates: mean error (sim - field), sigma of the error and a two-sided
one-sample t-test of the error against zero, with overlaid time series.

The recorded roll is the GPS's, already `gps_latency` old; the drive file places each value
at the time it was true (stamp - latency), so the simulated GPS, which delays it again,
lines up with the recording. Samples of a 10 Hz series are serially correlated: the t-test's
p value (as in the study) overstates the evidence; read the mean and sigma first.
"""
from __future__ import annotations

import argparse
import math
import sys
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy import stats as st

from boom_roll_common.cli_args import SEED_MAX, float_in, output_dir, regular_file, seed
from boom_roll_controller.errors import ControllerError
from boom_roll_sim.errors import SimError
from boom_roll_sim.metrics import LOG_PERIOD, RunSeries, filtered_angle_rate, resample_hold
from boom_roll_study.report import plots
from boom_roll_study.report.bagio import check_sensor, read_bag, shift_series
from boom_roll_study.report.errors import ReportError
from boom_roll_study.report.render import Document
from boom_roll_study.report.settings import resolve
from boom_roll_study.report.tables import text_table

DEG = 180.0 / math.pi
SIGNALS = (('chassis roll', 'deg', DEG), ('boom roll', 'deg', DEG), ('R2 height', 'mm', 1e3),
           ('chassis roll rate', 'deg/s', DEG), ('boom roll rate', 'deg/s', DEG))


@dataclass(frozen=True)
class ErrorStat:
    """Error (sim - field) of one signal on the common 10 Hz grid, SI units."""

    signal: str
    n: int
    mean: float
    sigma: float
    t: float
    p: float


def write_drive_file(path: Path, s: RunSeries, latency: float) -> float:
    """The chassis roll of `s` as a 10 Hz drive file; returns the field time (s) of the sim's
    t = 0. Invalid (NaN) samples are skipped: the last valid value is held."""
    ok = np.isfinite(s.chassis_roll)
    if np.count_nonzero(ok) < 2:
        raise ReportError(f'drive file {path}: the bag has fewer than 2 valid chassis roll samples')
    t, roll = s.chassis_t[ok], s.chassis_roll[ok]
    grid = t[0] + np.arange(int(math.floor((t[-1] - t[0]) / LOG_PERIOD + 1e-9)) + 1) * LOG_PERIOD
    values = resample_hold(t, roll, grid)
    times = grid - latency
    lines = ['# chassis roll of a field bag, placed at the time it was true (stamp - '
             f'{latency:g} s GPS latency)', 't,chassis_roll']
    lines += [f'{ti - times[0]:.3f},{v:.9f}' for ti, v in zip(times, values, strict=False)]
    try:
        path.write_text('\n'.join(lines) + '\n')
    except OSError as e:
        raise ReportError(f'drive file {path}: cannot write: {e.strerror}') from None
    return float(times[0])


def signals_on_grid(s: RunSeries, grid: np.ndarray, sensor: str = 'R2') -> dict[str, np.ndarray]:
    """The compared signals on `grid` with the study's filters (SI)."""
    cr, crr = filtered_angle_rate(s.chassis_t, s.chassis_roll, grid)
    br, brr = filtered_angle_rate(s.boom_t, s.boom_roll, grid)
    if sensor in s.height_names:
        h = resample_hold(s.heights_t, s.heights[:, s.height_names.index(sensor)], grid)
    else:
        h = np.full(grid.shape, np.nan)
    return {'chassis roll': cr, 'boom roll': br, 'R2 height': h, 'chassis roll rate': crr,
            'boom roll rate': brr}


def compare(field: RunSeries, sim: RunSeries, window: tuple[float, float],
            sensor: str = 'R2') -> tuple[list[ErrorStat], np.ndarray, dict[str, np.ndarray],
                                         dict[str, np.ndarray]]:
    """Error statistics of sim against field over `window` (both on the same time axis).
    Grid points where either value is missing (dropout, before the first sample) are left out."""
    grid = np.arange(math.ceil(window[0] / LOG_PERIOD - 1e-9),
                     math.floor(window[1] / LOG_PERIOD + 1e-9) + 1) * LOG_PERIOD
    a, b = signals_on_grid(field, grid, sensor), signals_on_grid(sim, grid, sensor)
    out = []
    for name, _, _ in SIGNALS:
        e = b[name] - a[name]
        e = e[np.isfinite(e)]
        if e.size < 3:
            out.append(ErrorStat(name, int(e.size), math.nan, math.nan, math.nan, math.nan))
            continue
        sd = float(np.std(e, ddof=1))
        if sd == 0.0:
            t, p = (0.0, 1.0) if float(np.mean(e)) == 0.0 else (math.inf, 0.0)
        else:
            res = st.ttest_1samp(e, 0.0)
            t, p = float(res.statistic), float(res.pvalue)
        out.append(ErrorStat(name, int(e.size), float(np.mean(e)), sd, t, p))
    return out, grid, a, b


def stat_rows(stats: Sequence[ErrorStat]) -> list[list[str]]:
    units = {n: (u, f) for n, u, f in SIGNALS}
    rows = []
    for s in stats:
        u, f = units[s.signal]
        rows.append([f'{s.signal} [{u}]', str(s.n), f'{s.mean * f:+.3f}', f'{s.sigma * f:.3f}',
                     f'{s.t:.2f}', f'{s.p:.3g}'])
    return rows


STAT_HEADER = ['signal', 'n', 'mean error', 'sigma of error', 't', 'p (two-sided)']


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog='validate', description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('bag', type=Path, help='field bag recorded by vehicle (or any bag with '
                    '/chassis/state, /boom/state, /boom/heights)')
    ap.add_argument('--style', help='controller style of the field run (default: constant, or '
                    "the --params file's)")
    ap.add_argument('--params', type=regular_file, help='controller params YAML of the field run')
    ap.add_argument('--set', dest='overrides', action='append', default=[], metavar='NAME=VALUE')
    ap.add_argument('--machine', default='30m', help='machine (30m, 36m or a YAML)')
    ap.add_argument('--seed', type=seed, default=0,
                    help=f'sensor noise seed of the replay, 0..{SEED_MAX}')
    ap.add_argument('--start', type=float_in(), help='window start, s from the first sample')
    ap.add_argument('--end', type=float_in(), help='window end, s from the first sample')
    ap.add_argument('--sensor', default='R2', help='height sensor compared (R2)')
    ap.add_argument('--drive-file', type=Path, help='where to write the drive file (default: '
                    'OUT/drive.csv, or a temporary file)')
    ap.add_argument('--out', type=output_dir, help='directory for the report and its PNGs')
    ap.add_argument('--format', choices=('md', 'html'), default='md')
    return ap


@dataclass(frozen=True)
class Validation:
    stats: list[ErrorStat]
    window: tuple[float, float]
    drive_file: Path
    field: RunSeries
    sim: RunSeries


def validate(bag: Path, params: object, machine: str = '30m', seed: int = 0,
             start: float | None = None, end: float | None = None, sensor: str = 'R2',
             drive_file: Path | None = None) -> Validation:
    """Replay the bag's chassis roll in the simulator and compare (see the module doc)."""
    from boom_roll_sim.batch import Case, run_batch
    from boom_roll_sim.machine import load_machine

    run = read_bag(bag, time_origin='first')
    check_sensor(sensor, [run])
    m = load_machine(machine)
    latency = m.imu_latency if m.imu_enabled else m.gps_latency
    if drive_file is None:
        drive_file = Path(tempfile.mkdtemp(prefix='validate_')) / 'drive.csv'
    t_zero = write_drive_file(drive_file, run.series, latency)
    result = run_batch([Case(f'drive_file:{drive_file}', controller=params,  # type: ignore[arg-type]
                             seed=seed, machine=machine)])[0]
    sim = shift_series(result.series, -t_zero)
    f_end = float(run.series.chassis_t[-1])
    w = (max(0.0, t_zero + 1.0) if start is None else start,
         min(f_end, float(sim.chassis_t[-1])) if end is None else end)
    if not w[1] > w[0]:
        raise ReportError(f'validate: window [{w[0]:g}, {w[1]:g}] s is empty')
    stats, _, _, _ = compare(run.series, sim, w, sensor)
    return Validation(stats, w, drive_file, run.series, sim)


def main(args: Sequence[str] | None = None) -> int:
    ap = build_parser()
    opts = ap.parse_args(sys.argv[1:] if args is None else args)
    try:
        params = resolve(opts.style, opts.params, opts.overrides)
        drive = opts.drive_file
        if opts.out is not None:
            opts.out.mkdir(parents=True, exist_ok=True)
            drive = drive or opts.out / 'drive.csv'
        v = validate(opts.bag, params, opts.machine, opts.seed, opts.start, opts.end,
                     opts.sensor, drive)
    except (ReportError, SimError, ControllerError) as e:
        print(f'validate: {e}', file=sys.stderr)
        return 2
    rows = stat_rows(v.stats)
    print(f'validate: {opts.bag} replayed as {v.drive_file}, window {v.window[0]:.1f}-'
          f'{v.window[1]:.1f} s, controller style {params.style}')
    print(text_table(STAT_HEADER, rows))
    if opts.out is not None:
        _, grid, a, b = compare(v.field, v.sim, v.window, opts.sensor)
        panels = [(f'{n}\n[{u}]', grid, a[n] * f, b[n] * f) for n, u, f in SIGNALS]
        plots.overlay(opts.out / 'validate_overlay.png', panels, ('field', 'sim'),
                      title=f'{opts.bag.name}: field vs simulator')
        doc = Document('Model validation')
        doc.para(f'Bag {opts.bag}; drive file {v.drive_file}; window {v.window[0]:.1f}-'
                 f'{v.window[1]:.1f} s; controller style {params.style}; machine {opts.machine}.')
        doc.para('Error = sim - field on the 10 Hz grid (study filters); t-test: two-sided, '
                 'one sample, against zero. The study\'s model on medium terrain: mean errors '
                 '-0.18 deg chassis roll, +0.16 deg boom roll, 0.00 deg/s chassis roll rate, '
                 '0.01 deg/s boom roll rate.')
        doc.table(STAT_HEADER, rows)
        doc.image('validate_overlay.png', 'field and simulator time series')
        path = doc.write(opts.out / f'validate.{opts.format}', opts.format)
        print(f'validate: wrote {path}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
