"""Which controller settings a bag ran, from what the bag holds: the styles on
/controller/status, the controller's start line on /rosout (its rate, currents, rates, hold
and ramp, and where the values came from: the params file(s) it was started with, or
overrides) and its later 'parameters changed' lines.

The preset is named when the start line names a file: the params file(s) a controller was
started with, or the one the bench or the vehicle took the values from (they hand the values
over as overrides and name the file in the controller's `preset` parameter, which the start
line gives first). A controller given bare overrides says so instead.

The start line is the bag's own controller's, not any /rosout line: /rosout is transient local,
so a bag also holds the recent lines of any live publisher in its domain, another graph's
controller included. Of the controller start lines, only those of the style the bag's own
/controller/status shows first count, and of those the one logged nearest to the bag's own
recorder's start ('recording to DIR', the line naming this bag's directory first); the
parameter changes are that controller's (its logger, logged after its start line).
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
# The recorder node's first line (boom_roll_recorder.node): 'recording to DIR (storage): topics'.
_RECORDING = 'recording to '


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


@dataclass(frozen=True)
class _Line:
    """One /rosout line: its log stamp (ns, the logging process's clock), logger, text."""

    stamp_ns: int
    name: str
    text: str


def _is_node(name: str, node: str) -> bool:
    return name == node or name.endswith(f'.{node}')


def _recording_start(lines: list[_Line], bag_name: str) -> int | None:
    """The log stamp of this bag's recorder's first line, None when the bag holds none."""
    starts = [line for line in lines
              if _is_node(line.name, 'recorder') and line.text.startswith(_RECORDING)]
    named = [line for line in starts
             if Path(line.text[len(_RECORDING):].split(' (')[0]).name == bag_name]
    chosen = named or starts
    return chosen[0].stamp_ns if chosen else None


def own_settings(styles: list[str], lines: list[_Line], bag_name: str) -> RunSettings:
    """The settings of the bag's own controller: `styles` from its /controller/status in
    order, `lines` its /rosout in bag order (see the module note for which line counts)."""
    styles = list(dict.fromkeys(styles))
    starts = [(line, m) for line in lines
              if _is_node(line.name, 'controller') and (m := _START.match(line.text))]
    if styles:
        starts = [(line, m) for line, m in starts if m['style'] == styles[0]]
    if not starts:
        return RunSettings(styles=tuple(styles))
    anchor = _recording_start(lines, bag_name)
    line, start = starts[0] if anchor is None else min(starts, key=lambda s: abs(s[0].stamp_ns - anchor))
    changes = tuple(c.text[len(_CHANGED):] for c in lines
                    if c.name == line.name and c.stamp_ns >= line.stamp_ns and c.text.startswith(_CHANGED))
    return RunSettings(styles=tuple(styles or [start['style']]), values=start['values'],
                       source=start['source'], changes=changes)


def read_settings(path: Path) -> RunSettings:
    """The controller settings `path` (a bag read by read_bag already) records."""
    from rosbags.highlevel import AnyReader, AnyReaderError

    from boom_roll_study.report.bagio import project_typestore

    styles: list[str] = []
    lines: list[_Line] = []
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
                    styles.append(msg.style)
                else:
                    stamp = int(msg.stamp.sec) * 1_000_000_000 + int(msg.stamp.nanosec)
                    lines.append(_Line(stamp, msg.name, msg.msg))
    except AnyReaderError as e:
        raise BagReadError(f'bag {path}: cannot read the controller topics: {e}') from None
    return own_settings(styles, lines, (path if path.is_dir() else path.parent).name)
