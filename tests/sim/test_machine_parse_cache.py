"""load_machine keeps the parsed YAML of the files it read, keyed by their text: a second load is
equal to the first, a changed file is read anew, a caller's changes never reach the kept copy."""
from __future__ import annotations

from pathlib import Path

from boom_roll_sim import machine
from boom_roll_sim.machine import load_machine


def test_a_changed_file_is_read_anew_and_the_kept_copy_is_never_changed(tmp_path: Path) -> None:
    text = (machine.config_dir() / 'machine_30m.yaml').read_text()
    old = 'chassis_mass: {value: 9000.0,'
    assert old in text
    f = tmp_path / 'machine_copy.yaml'
    f.write_text(text)
    first = load_machine(f)
    assert load_machine(f) == first == load_machine('30m')
    f.write_text(text.replace(old, 'chassis_mass: {value: 9100.0,'))
    assert load_machine(f).chassis_mass == 9100.0 and first.chassis_mass == 9000.0
    doc = machine._read_doc(f)
    doc['parameters'].clear()  # a caller's change
    assert machine._read_doc(f)['parameters']['chassis_mass']['value'] == 9100.0
