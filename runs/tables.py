"""yade-batch parameter tables: write them, read a row back.

Format (yade 2023.02a): first line = column names, one run per line, values
are Python literals without spaces (strings quoted), `description` names the
run. No `!` columns other than !THREADS (others crash yade-batch).
"""
from pathlib import Path
from typing import Any, Mapping, Sequence


def literal(v: Any) -> str:
    """Table cell for a value: repr() of numbers, quoted strings, lists without spaces."""
    if isinstance(v, bool) or not isinstance(v, (int, float, str, list)):
        raise ValueError(f"table value {v!r}: allowed int, float, str or list")
    text = repr(v).replace(" ", "")
    if isinstance(v, str) and (" " in v or not v):
        raise ValueError(f"table string {v!r}: allowed non-empty text without spaces")
    return text


def write_table(path: str | Path, rows: Sequence[Mapping[str, Any]]) -> Path:
    """Write rows (dicts with the same keys, one of them 'description'); return the path."""
    if not rows:
        raise ValueError("a table needs at least one row")
    cols = ["description"] + [k for k in rows[0] if k != "description"]
    lines = [" ".join(cols)]
    for r in rows:
        if set(r) != set(cols):
            raise ValueError(f"row {r.get('description')!r}: columns {sorted(r)} differ from {sorted(cols)}")
        lines.append(" ".join(str(r["description"]) if c == "description" else literal(r[c]) for c in cols))
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(str(path) + ".tmp")
    tmp.write_text("\n".join(lines) + "\n")
    tmp.replace(path)
    return Path(path)


def read_table(path: str | Path) -> list[tuple[int, dict[str, Any]]]:
    """[(line number, {column: python value})] of a table, as yade-batch reads it."""
    import ast
    text = Path(path).read_text().splitlines()
    usable = [(n + 1, ln.split("#")[0].split()) for n, ln in enumerate(text) if ln.split("#")[0].strip()]
    if not usable:
        raise ValueError(f"{path}: empty table")
    (_, head), rows, prev = usable[0], [], None
    for n, cells in usable[1:]:
        if len(cells) != len(head):
            raise ValueError(f"{path}:{n}: {len(cells)} values for {len(head)} columns {head}")
        row: dict[str, Any] = {}
        for c, cell in zip(head, cells):
            if cell == "=":
                if prev is None:
                    raise ValueError(f"{path}:{n}: '=' in the first row of column {c}")
                row[c] = prev[c]
            elif c == "description":
                row[c] = cell
            else:
                try:
                    row[c] = ast.literal_eval(cell)
                except (ValueError, SyntaxError):
                    raise ValueError(f"{path}:{n}: column {c}: {cell!r} is not a Python literal") from None
        rows.append((n, row))
        prev = row
    return rows
