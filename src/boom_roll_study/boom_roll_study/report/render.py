"""A small document model written as Markdown or HTML: headings, paragraphs, tables, images
(paths relative to the document's directory)."""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from html import escape
from pathlib import Path

from boom_roll_study.report.errors import ReportError
from boom_roll_study.report.tables import html_table, md_table

FORMATS = ('md', 'html')


@dataclass
class Document:
    title: str
    blocks: list[tuple[str, object]] = field(default_factory=list)

    def heading(self, text: str, level: int = 2) -> None:
        self.blocks.append(('h', (level, text)))

    def para(self, text: str) -> None:
        self.blocks.append(('p', text))

    def code(self, text: str) -> None:
        self.blocks.append(('code', text))

    def table(self, header: Sequence[str], rows: Sequence[Sequence[str]]) -> None:
        self.blocks.append(('table', (list(header), [list(r) for r in rows])))

    def image(self, rel_path: str, alt: str) -> None:
        self.blocks.append(('img', (rel_path, alt)))

    def markdown(self) -> str:
        out = [f'# {self.title}', '']
        for kind, v in self.blocks:
            if kind == 'h':
                level, text = v  # type: ignore[misc]
                out += ['#' * level + ' ' + text, '']
            elif kind == 'p':
                out += [str(v), '']
            elif kind == 'code':
                out += ['```', str(v), '```', '']
            elif kind == 'table':
                h, r = v  # type: ignore[misc]
                out += [md_table(h, r), '']
            elif kind == 'img':
                p, alt = v  # type: ignore[misc]
                out += [f'![{alt}]({p})', '']
        return '\n'.join(out).rstrip() + '\n'

    def html(self) -> str:
        out = ['<!DOCTYPE html>', '<html><head><meta charset="utf-8">',
               f'<title>{escape(self.title)}</title>',
               '<style>body{font-family:sans-serif;max-width:70em;margin:auto}'
               'table{border-collapse:collapse}td,th{border:1px solid #bbb;padding:2px 6px;'
               'text-align:right}td:first-child{text-align:left}</style></head><body>',
               f'<h1>{escape(self.title)}</h1>']
        for kind, v in self.blocks:
            if kind == 'h':
                level, text = v  # type: ignore[misc]
                out.append(f'<h{level}>{escape(text)}</h{level}>')
            elif kind == 'p':
                out.append(f'<p>{escape(str(v))}</p>')
            elif kind == 'code':
                out.append(f'<pre>{escape(str(v))}</pre>')
            elif kind == 'table':
                h, r = v  # type: ignore[misc]
                out.append(html_table(h, r))
            elif kind == 'img':
                p, alt = v  # type: ignore[misc]
                out.append(f'<p><img src="{escape(p)}" alt="{escape(alt)}"></p>')
        out.append('</body></html>')
        return '\n'.join(out) + '\n'

    def write(self, path: str | Path, fmt: str) -> Path:
        if fmt not in FORMATS:
            raise ReportError(f'format {fmt!r} must be one of {", ".join(FORMATS)}')
        p = Path(path)
        try:
            p.write_text(self.markdown() if fmt == 'md' else self.html(), encoding='utf-8')
        except OSError as e:
            raise ReportError(f'{p}: cannot write the report: {e.strerror}') from None
        return p
