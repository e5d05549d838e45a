"""HTML pieces of the report: inline CSS, escaped text, tables, paragraphs, lists."""
import html
import math

import numpy as np

CSS = """body{font-family:sans-serif;max-width:1150px;margin:2em auto;padding:0 1em;color:#222}
table{border-collapse:collapse;margin:.6em 0 1.4em}th,td{border:1px solid #bbb;padding:.2em .6em;text-align:right}
th{background:#eee}td:first-child,th:first-child{text-align:left}
caption{text-align:left;font-weight:bold;padding:.3em 0}
.note{background:#fff4d6;padding:.4em .8em;border-left:4px solid #e0a800}img{max-width:100%}
figure{margin:1.5em 0}figcaption{font-size:.9em;color:#444}"""

def esc(text):
    """HTML-escaped text."""
    return html.escape(str(text))

def fmt(x, spec=".4g"):
    """A value as table text: 'n/a' for None or NaN, text as it is, integers and numbers >= 1e4 in
    full, lists joined by commas, other numbers with `spec`."""
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "n/a"
    if isinstance(x, str):
        return x
    if isinstance(x, (list, tuple)):
        return ", ".join(fmt(v, spec) for v in x)
    if isinstance(x, (int, np.integer)) or abs(x) >= 1e4:
        return f"{x:.0f}"
    return format(x, spec)

def pm(mean, sd):
    """'mean ± sd' as text."""
    return f"{fmt(mean)} ± {fmt(sd)}"

def table(header, rows, caption=None):
    """An HTML table; cells are text or numbers (shown with fmt), all escaped."""
    cap = f"<caption>{esc(caption)}</caption>" if caption else ""
    head = "".join(f"<th>{esc(h)}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td>{esc(c if isinstance(c, str) else fmt(c))}</td>" for c in row)
                   + "</tr>\n" for row in rows)
    return f"<table>{cap}\n<tr>{head}</tr>\n{body}</table>\n"

def para(text, note=False):
    """An escaped paragraph; note=True highlights it."""
    return f"<p{' class=note' if note else ''}>{esc(text)}</p>\n"

def bullets(items):
    """An escaped bullet list."""
    return "<ul>\n" + "".join(f"<li>{esc(i)}</li>\n" for i in items) + "</ul>\n"
