"""Which controller settings a bag ran, from what the bag holds: the styles on
/controller/status, the controller's start line on /rosout (its rate, currents, rates, hold
and ramp, and where the values came from: the params file(s) it was started with, or
overrides) and its later 'parameters changed' lines.

The preset is named when the start line names a file: the params file(s) a controller was
started with, or the one the bench or the vehicle took the values from (they hand the values
over as overrides and name the file in the controller's `preset` parameter, which the start
line gives first). A controller given bare overrides says so instead.
"""
from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

from boom_roll_study.report.errors import BagReadError

STATUS_TOPIC = '/controller/status'
ROSOUT_TOPIC = '/rosout'
# The controller node's start line (boom_roll_controller.node), one field per value.
_START = re.compile(r"^style '(?P<style>[^']*)', (?P<values>[^;]* Hz, [^;]*); from (?P<source>.*)$")
_CHANGED = 'parameters changed: '


@dataclass(frozen=True)
class RunSettings:
    """What a bag says about its controller: styles in order of appearance on the status
    topic, the start line's values and source, the parameter changes logged after it."""

    styles: tuple[str, ...] = ()
    values: str | None = None  # '50 Hz, default 0 A (5 kN*s/m), ...' as logged
    source: str | None = None  # 'overrides a, b, ...' or the params file(s)
    changes: tuple[str, ...] = ()

    @property
    def style(self) -> str:
        if not self.styles:
            return f'unknown (no {STATUS_TOPIC})'
        return ', '.join(self.styles) + (' (changed during the run)' if len(self.styles) > 1 else '')

    @property
    def preset(self) -> str:
        if self.source is None:
            return f'unknown (no controller start line on {ROSOUT_TOPIC})'
        files = [Path(w.strip(',;')).name for w in self.source.split()
                 if w.strip(',;').endswith(('.yaml', '.yml'))]
        text = (', '.join(files) if files
                else 'not recorded (the program gave the controller its values as overrides)')
        if self.changes:
            text += f'; {len(self.changes)} parameter change(s) during the run'
        return text

    def describe(self) -> str:
        values = f'; {self.values}' if self.values else ''
        return f'style {self.style}; preset {self.preset}{values}'


def _is_controller(name: str) -> bool:
    return name == 'controller' or name.endswith('.controller')


def read_settings(path: Path) -> RunSettings:
    """The controller settings `path` (a bag read by read_bag already) records."""
    from rosbags.highlevel import AnyReader, AnyReaderError

    from boom_roll_study.report.bagio import project_typestore

    styles: list[str] = []
    start: re.Match[str] | None = None
    changes: list[str] = []
    try:
        with AnyReader([path], default_typestore=project_typestore()) as reader:
            conns = [c for c in reader.connections if c.topic in (STATUS_TOPIC, ROSOUT_TOPIC)]
            # rosbags reads every connection when given none
            for conn, _, raw in reader.messages(connections=conns) if conns else ():
                try:
                    msg = reader.deserialize(raw, conn.msgtype)
                except (AnyReaderError, KeyError):  # a type this bag does not define: no answer
                    continue
                if conn.topic == STATUS_TOPIC:
                    if not styles or styles[-1] != msg.style:
                        styles.append(msg.style)
                elif _is_controller(msg.name):
                    if start is None:
                        start = _START.match(msg.msg)
                    if msg.msg.startswith(_CHANGED):
                        changes.append(msg.msg[len(_CHANGED):])
    except AnyReaderError as e:
        raise BagReadError(f'bag {path}: cannot read the controller topics: {e}') from None
    if start is None:
        return RunSettings(styles=tuple(dict.fromkeys(styles)), changes=tuple(changes))
    return RunSettings(styles=tuple(dict.fromkeys(styles or [start['style']])),
                       values=start['values'], source=start['source'], changes=tuple(changes))
