"""The experiments' fixed text (docs/experiments.md): every section the code asks for is
there, none is left over, and a missing one is refused naming it."""
from __future__ import annotations

import re
from pathlib import Path

import pytest

from boom_roll_study.experiments import common
from boom_roll_study.report.errors import ReportError

PACKAGE = Path(common.__file__).parent


def _keys_in_code() -> set[str]:
    found: set[str] = set()
    for path in PACKAGE.glob('*.py'):
        source = path.read_text()
        found |= set(re.findall(r"\b(?:text|block)\('([\w.]+)'\)", source))
        # exp4 asks for one study text per scenario: text(f'exp4.study.{scen}')
        found |= {f'exp4.study.{s}' for s in ('wing_raise', 'terrain_mild', 'terrain_medium',
                                              'terrain_aggressive')
                  if "text(f'exp4.study.{scen}')" in source}
    return found


def test_every_section_the_code_asks_for_is_in_the_docs_and_none_is_left_over():
    assert set(common._sections()) == _keys_in_code()


def test_a_paragraph_is_its_lines_joined():
    assert '\n' not in common.text('exp2.why')
    assert common.text('exp2.why').startswith("How the trigger's signals reach the controller ")
    assert common.block('header').startswith("# Results: the study's simulation experiments\n\n")


def test_a_missing_section_is_refused_naming_it():
    with pytest.raises(ReportError, match=r'experiments\.md: no section <!-- text: nope --> \(has header, '):
        common.text('nope')


def test_no_fixed_text_refers_outside_the_repository():
    body = (common.source_docs_dir() / common.TEXT_FILE).read_text()
    assert 'DOMAIN' not in body and '../shared' not in body
