"""What a program's refusal looks like: one line naming the option, after argparse's usage."""
from __future__ import annotations


def refusal_line(prog: str, stderr: str) -> str:
    """The one line of `stderr` that says why `prog` refused; argparse's usage block before
    it is allowed (its 'usage:' line and the indented lines that continue it), nothing else.
    AssertionError when there is a traceback, no such line, or more than one other line."""
    assert 'Traceback' not in stderr, stderr[-3000:]
    lines = [line for line in stderr.strip().splitlines() if line.strip()]
    if lines and lines[0].startswith('usage:'):
        lines = lines[1:]
        while lines and lines[0].startswith(' '):
            lines = lines[1:]
    assert len(lines) == 1, f'expected one line, got {len(lines)}:\n{stderr[-3000:]}'
    assert lines[0].startswith(f'{prog}: '), lines[0]
    return lines[0]
