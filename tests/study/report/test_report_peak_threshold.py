"""report's peak row is labelled with the threshold it was counted with; a threshold that is
no angle in (0, 90] deg is refused by name."""
from __future__ import annotations

import re
from pathlib import Path

import pytest

from boom_roll_controller.params import ControllerParams
from boom_roll_sim.batch import Case, run_batch
from boom_roll_study.report.bagio import write_series_bag
from boom_roll_study.report.cli import main


@pytest.fixture(scope='module')
def bag(tmp_path_factory) -> Path:
    r = run_batch([Case('wing_raise', ControllerParams(style='constant'), seed=0, duration=4.0)])[0]
    return write_series_bag(tmp_path_factory.mktemp('peaks') / 'run', r.series)


def _peaks(out: str) -> tuple[str, int]:
    row = next(line for line in out.splitlines() if line.startswith('Boom peaks'))
    m = re.fullmatch(r'(Boom peaks > \S+ deg) \[count\]\s+(\d+)', row)
    assert m, row
    return m[1], int(m[2])


def test_the_label_names_the_threshold_counted_with(bag, capsys):
    assert main([str(bag)]) == 0
    default = _peaks(capsys.readouterr().out)
    assert main([str(bag), '--peak-threshold-deg', '1.0']) == 0
    wide = _peaks(capsys.readouterr().out)
    assert default[0] == 'Boom peaks > 0.25 deg' and wide[0] == 'Boom peaks > 1 deg'
    assert wide[1] <= default[1]


@pytest.mark.parametrize('value', ['-1', '0', 'nan', 'inf', '91', 'x'])
def test_a_threshold_that_is_no_angle_is_refused(bag, capsys, value):
    with pytest.raises(SystemExit) as exit_:
        main([str(bag), '--peak-threshold-deg', value])
    assert exit_.value.code == 2
    assert capsys.readouterr().err.strip().splitlines()[-1] == (
        f"report: error: argument --peak-threshold-deg: {value!r}: allowed an angle in deg in (0, 90]")
