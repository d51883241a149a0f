"""``report.html``: a report as one self-contained page, to open in any browser or send as one file.

The page holds what ``report.md`` holds (the paper's numbers beside ours, the table per condition,
the figures), read from the same markdown lines so the two never disagree, with the figures as
base64 PNG data URIs, and a performance's video with its sound as a base64 ``<video>`` data URI:
the ``video`` given, or else the last evaluation video (``eval/step_N.mp4``, or an evaluation's
``video.mp4``) of the best run that has one, a video with a sound track before a silent one.
Plain string templates and ``html.escape``: no template engine to install.
"""

from __future__ import annotations

import base64
import html
import logging
import re
import subprocess
from pathlib import Path

log = logging.getLogger(__name__)

STYLE = """
body { font-family: system-ui, -apple-system, "Segoe UI", sans-serif; color: #1d232b; background: #f6f7f9;
       margin: 0; line-height: 1.45; }
main { max-width: 1080px; margin: 0 auto; padding: 24px 32px 48px; background: #fff; min-height: 100vh; }
header { border-bottom: 3px solid #2b6cb0; margin-bottom: 8px; }
h1 { font-size: 28px; margin: 8px 0 4px; }
h2 { font-size: 20px; margin: 28px 0 10px; color: #2b4a6f; border-bottom: 1px solid #dde3ea; padding-bottom: 4px; }
p.lead { color: #4a5563; margin: 4px 0 12px; }
table { border-collapse: collapse; margin: 8px 0 14px; font-size: 14px; }
th, td { border: 1px solid #d5dbe2; padding: 4px 10px; text-align: left; vertical-align: top; }
th { background: #eef2f7; }
tr:nth-child(even) td { background: #fafbfc; }
td.num { text-align: right; font-variant-numeric: tabular-nums; white-space: nowrap; }
td.none { color: #8a94a3; }
ul { margin: 6px 0 12px; padding-left: 22px; font-size: 14px; }
code { background: #f0f2f5; padding: 0 3px; border-radius: 3px; font-size: 90%; }
figure { margin: 12px 0 20px; }
figure img { display: block; max-width: 100%; height: auto; border: 1px solid #e2e6eb; }
figcaption { font-size: 14px; color: #4a5563; margin-top: 4px; }
video { display: block; width: 640px; max-width: 100%; background: #000; }
p.note { font-size: 13px; color: #5b6573; }
"""

PAGE = """<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>{title}</title>
<style>{style}</style>
</head>
<body>
<main>
<header><h1>{title}</h1>{lead}</header>
{body}
</main>
</body>
</html>
"""


def _inline(text: str) -> str:
    """One line of the report's markdown as HTML: escaped, with its ``code`` and **bold**."""
    out = html.escape(text, quote=False)
    out = re.sub(r"`([^`]+)`", r"<code>\1</code>", out)
    return re.sub(r"\*\*([^*]+)\*\*", r"<strong>\1</strong>", out)


def _cells(line: str) -> list[str]:
    return [c.strip() for c in line.strip().strip("|").split("|")]


def _numeric(cell: str) -> bool:
    """A cell that reads as a number (``0.98 ± 0.02``, ``1.87x``, ``12``): right-aligned."""
    return bool(re.fullmatch(r"[-+]?\d[\d.]*x?( ± [\d.]+)?( \(n=\d+\))?( \([\d. /]+\))?", cell))


def _cell(cell: str) -> str:
    kind = ' class="num"' if _numeric(cell) else ' class="none"' if cell in ("not run", "-") else ""
    return f"<td{kind}>{_inline(cell)}</td>"


def _table(rows: list[str]) -> str:
    head, body = _cells(rows[0]), [_cells(r) for r in rows[2:]]
    out = ["<table>", "<thead><tr>" + "".join(f"<th>{_inline(c)}</th>" for c in head) + "</tr></thead>", "<tbody>"]
    for cells in body:
        out.append("<tr>" + "".join(_cell(c) for c in cells) + "</tr>")
    return "\n".join(out + ["</tbody>", "</table>"])


def _image(alt: str, file: str, base: Path) -> str:
    path = base / file
    if not path.is_file():  # say so rather than embed a broken image
        return f'<p class="note">(figure {html.escape(file)} missing)</p>'
    data = base64.b64encode(path.read_bytes()).decode("ascii")
    return (f'<figure><img alt="{html.escape(alt)}" src="data:image/png;base64,{data}">'
            f"<figcaption>{_inline(alt)}</figcaption></figure>")


def markdown_html(lines: list[str], base: Path) -> str:
    """The markdown the report writes (headings, paragraphs, lists, pipe tables, images) as HTML,
    the images read from ``base`` and embedded."""
    out, i = [], 0
    while i < len(lines):
        line = lines[i]
        if not line.strip():
            i += 1
        elif line.startswith("#"):
            level = min(len(line) - len(line.lstrip("#")) + 1, 4)  # the page's h1 is its title: one level down
            out.append(f"<h{level}>{_inline(line.lstrip('#').strip())}</h{level}>")
            i += 1
        elif line.startswith("|"):
            j = i
            while j < len(lines) and lines[j].startswith("|"):
                j += 1
            out.append(_table(lines[i:j]))
            i = j
        elif line.startswith("- "):
            j = i
            while j < len(lines) and lines[j].startswith("- "):
                j += 1
            out.append("<ul>" + "".join(f"<li>{_inline(x[2:])}</li>" for x in lines[i:j]) + "</ul>")
            i = j
        elif m := re.fullmatch(r"!\[([^\]]*)\]\(([^)]+)\)", line.strip()):
            out.append(_image(m.group(1), m.group(2), base))
            i += 1
        else:
            out.append(f"<p>{_inline(line)}</p>")
            i += 1
    return "\n".join(out)


def has_sound(video: Path) -> bool:
    """Whether ``video`` has an audio stream (ffmpeg's description of its input)."""
    import imageio_ffmpeg

    probe = subprocess.run([imageio_ffmpeg.get_ffmpeg_exe(), "-hide_banner", "-i", str(video)], capture_output=True,
                           text=True)
    return bool(re.search(r"Stream #\d+:\d+.*: Audio:", probe.stderr))


def find_video(sweep_dir: Path, rows: list[dict]) -> Path | None:
    """The last evaluation video of the best run that has one: runs with a sound track first, then
    the higher F1; None when no run recorded one."""
    f1 = {r["run"]: r["f1"] if r["f1"] is not None else -1.0 for r in rows}
    best: dict[str, Path] = {}
    for run in f1:
        steps = [p for p in (sweep_dir / run / "eval").glob("step_*.mp4") if p.stem.split("_")[1].isdigit()]
        if steps:
            best[run] = max(steps, key=lambda p: int(p.stem.split("_")[1]))
        elif (sweep_dir / run / "video.mp4").is_file():
            best[run] = sweep_dir / run / "video.mp4"
    if not best:
        return None
    return max(best.values(), key=lambda p: (has_sound(p), f1[p.parent.name if p.name == "video.mp4" else
                                                             p.parent.parent.name]))


def _video(video: Path | None, base: Path) -> str:
    if video is None:
        return ('<p class="note">No video was recorded in these runs (a run records its last evaluation; '
                "or pass <code>video=PATH</code> to <code>dexdrummer report</code>).</p>")
    sound = has_sound(video)
    data = base64.b64encode(video.read_bytes()).decode("ascii")
    try:  # a run's video by its place in the sweep, another as it was given
        name = f"<code>{html.escape(str(video.resolve().relative_to(base.resolve().parent)))}</code>"
    except ValueError:
        name = f"<code>{html.escape(str(video))}</code>, given as <code>video=</code> (not one of these runs)"
    note = "with its sound" if sound else "silent: no sound track (FluidSynth missing when it was recorded?)"
    return (f'<video controls preload="auto" src="data:video/mp4;base64,{data}"></video>'
            f'<p class="note">{name}, {video.stat().st_size / 1e6:.1f} MB, {note}.</p>')


def write_html(path: Path, title: str, lead: list[str], sections: list[tuple[str, list[str]]],
               video: Path | None) -> Path:
    """The page: ``title``, its ``lead`` (markdown lines), then each ``(heading, markdown lines)``
    section with content, the video after the first (the paper's numbers, when there are any)."""
    base = path.parent
    parts = []
    for n, (heading, lines) in enumerate(sections):
        if lines:
            parts.append(f"<section><h2>{_inline(heading)}</h2>\n{markdown_html(lines, base)}</section>")
        if n == 0:
            parts.append(f"<section><h2>The performance</h2>\n{_video(video, base)}</section>")
    lead_html = "".join(f'<p class="lead">{_inline(x)}</p>' for x in lead if x.strip())
    path.write_text(PAGE.format(title=html.escape(title), style=STYLE, lead=lead_html, body="\n".join(parts)))
    if path.stat().st_size > 2e6:
        log.info("%s: %.1f MB (the figures and the video are inside it)", path, path.stat().st_size / 1e6)
    return path
