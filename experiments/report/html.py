"""HTML pieces of the report: escaping, tables, images, the plotly figure script and the page.

The page carries two small scripts so that a headless browser's DOM dump shows what a reader
would see: every error the page raised (``<body data-errors>``) and, with ``?check=1``, the
natural size of every image (``<body data-imgcheck>``).
"""

from __future__ import annotations

import html
import json
import os
from pathlib import Path

# With ?check=1 the page records, after loading, every image's natural size in
# <body data-imgcheck="...">, so a headless browser's --dump-dom shows whether each resolved.
_CHECK_SCRIPT = """<script>
window.addEventListener('load', function () {
  if (!/[?&]check=1/.test(window.location.search)) return;
  var out = [];
  document.querySelectorAll('img').forEach(function (im) {
    out.push({src: im.getAttribute('src'), w: im.naturalWidth, h: im.naturalHeight,
              complete: im.complete});
  });
  document.body.setAttribute('data-imgcheck', JSON.stringify(out));
});
</script>"""

# First script of the page: every uncaught error, failed resource, unhandled promise rejection
# and console.error call is kept in <body data-errors="[...]">, so a DOM dump shows them.
_ERROR_SCRIPT = """<script>
(function () {
  var errs = [];
  function show() {
    if (document.body) document.body.setAttribute('data-errors', JSON.stringify(errs));
  }
  function record(msg) { errs.push(String(msg)); show(); }
  window.addEventListener('error', function (e) {
    var t = e.target;
    if (t && t !== window && (t.src || t.href)) record('failed to load ' + (t.src || t.href));
    else record(e.message || e);
  }, true);
  window.addEventListener('unhandledrejection', function (e) {
    record('unhandled rejection: ' + (e.reason && e.reason.stack || e.reason));
  });
  var original = console.error;
  console.error = function () {
    record(Array.prototype.map.call(arguments, String).join(' '));
    return original.apply(console, arguments);
  };
  document.addEventListener('DOMContentLoaded', show);
})();
</script>"""

_STYLE = """<style>
body { font-family: sans-serif; max-width: 1200px; margin: 2em auto; color: #222; }
table { border-collapse: collapse; margin: 1em 0; font-size: 0.85em; }
th, td { border: 1px solid #bbb; padding: 3px 7px; text-align: right; }
th { background: #eee; } td:first-child, th:first-child { text-align: left; }
img { max-width: 100%; border: 1px solid #ddd; margin: 0.5em 0; }
p.note { color: #555; font-size: 0.9em; }
</style>"""


def esc(text) -> str:
    """``text`` (any object, through ``str``) escaped for HTML."""
    return html.escape(str(text))


def table(rows: list[dict], columns: list[str], fmt: dict | None = None) -> str:
    """An HTML table of ``rows`` (dicts) in the order of ``columns``.

    ``fmt`` maps a column to a function of the whole row giving the cell's text; other floats
    get three decimals, ``None`` an empty cell.
    """
    fmt = fmt or {}
    head = "".join(f"<th>{esc(c)}</th>" for c in columns)
    body = []
    for r in rows:
        cells = []
        for c in columns:
            v = r.get(c)
            if c in fmt:
                v = fmt[c](r)
            elif isinstance(v, float):
                v = f"{v:.3f}"
            cells.append(f"<td>{esc('' if v is None else v)}</td>")
        body.append("<tr>" + "".join(cells) + "</tr>")
    return f"<table><tr>{head}</tr>{''.join(body)}</table>"


def img(root: Path, path: Path, alt: str) -> str:
    """An ``<img>`` of ``path`` linked relative to the report's folder ``root``."""
    rel = os.path.relpath(path, root)
    return f'<img src="{esc(rel)}" alt="{esc(alt)}">'


def figure_script(figure_json: str, div_id: str = "view3d") -> str:
    """The ``<script>`` that draws a plotly figure JSON into ``div_id`` and records the result.

    After every drawing (the first, and each redraw after a resize), ``<body data-{div_id}>``
    holds ``{"drawn": true, "webgl": …, "rect": [left, top, width, height]}`` in page pixels,
    so a headless browser's DOM dump shows that the view was drawn and where.
    """
    safe = figure_json.replace("</", "<\\/")  # no accidental end of the script element
    return (
        "<script>\n(function () {\n"
        f"  var fig = {safe};\n"
        f"  var div = document.getElementById({json.dumps(div_id)});\n"
        "  var config = {responsive: true, displaylogo: false, scrollZoom: true};\n"
        "  function record() {\n"
        "    var r = div.getBoundingClientRect();\n"
        "    var gl = !!document.createElement('canvas').getContext('webgl');\n"
        f"    document.body.setAttribute('data-{div_id}', JSON.stringify({{drawn: true,\n"
        "      webgl: gl,\n"
        "      rect: [r.left + window.scrollX, r.top + window.scrollY, r.width, r.height]}));\n"
        "  }\n"
        "  Plotly.newPlot(div, fig.data, fig.layout, config).then(function () {\n"
        "    record();\n"
        "    div.on('plotly_afterplot', record);  // again after a responsive resize\n"
        "  });\n"
        "})();\n</script>"
    )


def page(title: str, parts: list[str], scripts: str = "") -> str:
    """The whole HTML page: ``parts`` in order, then ``scripts`` and the image check."""
    return (
        "<!DOCTYPE html><html><head><meta charset='utf-8'>"
        f"<title>{esc(title)}</title>{_ERROR_SCRIPT}{_STYLE}</head><body>"
        + "\n".join(parts)
        + scripts
        + _CHECK_SCRIPT
        + "</body></html>\n"
    )
