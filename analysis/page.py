"""The report's index page, said once and written twice: as Markdown and as HTML.

The report builds a list of blocks (headings, paragraphs, figures, tables, ...);
`to_markdown` and `to_html` each render that one list, so the two pages cannot
drift apart in what they show.
"""

from __future__ import annotations

import html
from dataclasses import dataclass

import pandas as pd

from analysis import tables


@dataclass
class Text:
    """A run of text with optional inline links and code: (kind, text[, target]) parts,
    kind one of "text", "bold", "code", "link"."""

    parts: tuple[tuple[str, ...], ...]

    def md(self) -> str:
        out = []
        for kind, text, *target in self.parts:
            if kind == "bold":
                out.append(f"**{text}**")
            elif kind == "code":
                out.append(f"`{text}`")
            elif kind == "link":
                out.append(f"[{text}]({target[0]})")
            else:
                out.append(text)
        return "".join(out)

    def html(self) -> str:
        out = []
        for kind, text, *target in self.parts:
            if kind == "bold":
                out.append(f"<b>{html.escape(text)}</b>")
            elif kind == "code":
                out.append(f"<code>{html.escape(text)}</code>")
            elif kind == "link":
                out.append(f'<a href="{target[0]}">{text}</a>')
            else:
                out.append(html.escape(text))
        return "".join(out)


def text(*parts) -> Text:
    """`text("plain", ("link", "csv", "t.csv"), ...)`: a str is plain text."""
    return Text(tuple(("text", p) if isinstance(p, str) else tuple(p) for p in parts))


@dataclass
class Heading:
    level: int
    title: str | Text
    id: str = ""

    def md(self) -> str:
        return self.title.md() if isinstance(self.title, Text) else self.title

    def html(self) -> str:
        return self.title.html() if isinstance(self.title, Text) else html.escape(self.title)


@dataclass
class Paragraph:
    body: Text
    css: str = ""  # an HTML class, e.g. "caption"


@dataclass
class Bullets:
    items: list[str]


@dataclass
class Figure:
    file: str
    title: str


@dataclass
class FileLink:
    """A figure that a page cannot show inline (a PDF): a link to it."""

    file: str
    title: str


@dataclass
class TableBlock:
    title: str
    csv: str
    frame: pd.DataFrame
    digits: int | dict
    bold_title: bool = True  # Markdown: **title** ([csv](...)); HTML: in a <details>


@dataclass
class Frame:
    """A table without a title of its own."""

    frame: pd.DataFrame
    digits: int | dict


@dataclass
class RunLine:
    """One run of the runs list: name, path and what its meta says."""

    run: str
    path: str
    code_version: str
    created: str
    command: str
    extra: str  # JSON of the other meta keys, or ""
    extra_pretty: str
    config: str


@dataclass
class Toc:
    """A table of contents: (title, anchor id) per entry, linked on the same page."""

    entries: list[tuple[str, str]]


Block = Heading | Paragraph | Bullets | Figure | FileLink | TableBlock | Frame | RunLine | Toc


def to_markdown(blocks: list[Block]) -> str:
    md: list[str] = []
    for b in blocks:
        if isinstance(b, Heading):
            if b.id:  # an explicit anchor, the same in every Markdown renderer
                md.append(f'<a id="{b.id}"></a>')
            md += [f"{'#' * b.level} {b.md()}", ""]
        elif isinstance(b, Toc):
            md += [f"- [{t}](#{i})" for t, i in b.entries] + [""]
        elif isinstance(b, Paragraph):
            md += [b.body.md(), ""]
        elif isinstance(b, Bullets):
            md += [f"- {n}" for n in b.items] + [""]
        elif isinstance(b, Figure):
            md += [f"![{b.title}]({b.file})", ""]
        elif isinstance(b, FileLink):
            md += [f"[{b.title}]({b.file})", ""]
        elif isinstance(b, TableBlock):
            md += [f"**{b.title}** ([csv]({b.csv}))", "", tables.to_markdown(b.frame, b.digits)]
        elif isinstance(b, Frame):
            md.append(tables.to_markdown(b.frame, b.digits))
        elif isinstance(b, RunLine):
            line = f"- **{b.run}** ({b.path}): code {b.code_version}, created {b.created}"
            if b.command:
                line += f", command `{b.command}`"
            md.append(line)
            if b.extra:
                md.append(f"  - meta: `{b.extra}`")
            if b.config:
                md += ["", "  <details><summary>config.yaml</summary>", "", "```yaml",
                       b.config.rstrip(), "```", "", "  </details>", ""]  # fmt: skip
    return "\n".join(md) + "\n"


def to_html(blocks: list[Block], title: str, css: str) -> str:
    body: list[str] = []
    for b in blocks:
        if isinstance(b, Heading):
            anchor = f' id="{b.id}"' if b.id else ""
            body.append(f"<h{b.level}{anchor}>{b.html()}</h{b.level}>")
        elif isinstance(b, Paragraph):
            css_class = f' class="{b.css}"' if b.css else ""
            body.append(f"<p{css_class}>{b.body.html()}</p>")
        elif isinstance(b, Bullets):
            body += ["<ul>"] + [f"<li>{html.escape(n)}</li>" for n in b.items] + ["</ul>"]
        elif isinstance(b, Toc):
            body += (["<nav><ul>"]
                     + [f'<li><a href="#{i}">{html.escape(t)}</a></li>' for t, i in b.entries]
                     + ["</ul></nav>"])  # fmt: skip
        elif isinstance(b, Figure):
            body.append(f'<figure><img src="{b.file}" alt="{html.escape(b.title)}"></figure>')
        elif isinstance(b, FileLink):
            body.append(f'<p><a href="{b.file}">{html.escape(b.file)}</a></p>')
        elif isinstance(b, TableBlock):
            body += [
                f"<details open><summary>{html.escape(b.title)} "
                f'(<a href="{b.csv}">csv</a>)</summary>',
                f'<div class="scroll">{tables.to_html(b.frame, b.digits)}</div>',
                "</details>",
            ]
        elif isinstance(b, Frame):  # a wide table scrolls in its box, the page does not
            body.append(f'<div class="scroll">{tables.to_html(b.frame, b.digits)}</div>')
        elif isinstance(b, RunLine):
            command = f", command <code>{html.escape(b.command)}</code>" if b.command else ""
            body.append(
                f"<h3>{html.escape(b.run)}</h3><p>{html.escape(b.path)}: code "
                f"{html.escape(b.code_version)}, created {html.escape(b.created)}{command}</p>"
            )
            if b.extra:
                body.append(f"<pre>{html.escape(b.extra_pretty)}</pre>")
            if b.config:
                body.append(
                    "<details><summary>config.yaml</summary><pre>"
                    + html.escape(b.config)
                    + "</pre></details>"
                )
    return (
        f"<!DOCTYPE html>\n<html><head><meta charset='utf-8'><title>{html.escape(title)}</title>"
        f"<style>{css}</style></head><body>\n" + "\n".join(body) + "\n</body></html>\n"
    )
