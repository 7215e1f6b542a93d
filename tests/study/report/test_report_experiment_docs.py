"""experiment writes where it is told: without --docs into ./experiment_results, never over the
committed docs/ silently; a rerun into the same directory says which sections it replaced."""
from __future__ import annotations

import hashlib
from pathlib import Path

import pytest

from boom_roll_study.experiments.cli import DEFAULT_DOCS, main
from boom_roll_study.experiments.common import source_docs_dir


def _digests(root: Path) -> dict[str, str]:
    return {str(p.relative_to(root)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(root.rglob('*')) if p.is_file()}


@pytest.mark.slow
def test_without_docs_the_committed_results_stay_and_a_rerun_names_what_it_replaced(
        tmp_path, monkeypatch, capsys):
    committed = source_docs_dir()
    before = _digests(committed)
    monkeypatch.chdir(tmp_path)
    assert main(['1', '--quick', '--no-progress']) == 0
    out = capsys.readouterr().out
    assert f'wrote {Path(DEFAULT_DOCS) / "results.md"}' in out and 'replacing' not in out
    assert (tmp_path / DEFAULT_DOCS / 'results' / 'exp1.md').is_file()
    assert _digests(committed) == before
    assert main(['1', '--quick', '--no-progress']) == 0
    assert 'replacing section(s) 1 of an earlier run' in capsys.readouterr().out
