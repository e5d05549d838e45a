"""What a derived file was made from, so that a later step refuses outputs of other inputs.

A record is {path relative to the results folder: sha256 of its bytes (None: absent)}, written with
the outputs it describes (a step's folder: <folder>/made_from.json; a JSON output: its "made_from"
key). stale() compares a record with the files of now and names the step to run again.
"""
from pathlib import Path
from typing import Any, Iterable

from core.atomic import sha256
from core.schema import ConfigError

RECORD = "made_from.json"


class Stale(ConfigError):
    """A derived file made from other inputs than those of now (bad input, exit 2): the message
    names the step to run again."""

    def __init__(self, message: str) -> None:
        ValueError.__init__(self, message)
        self.key, self.value, self.allowed = None, None, message


def record(root: str | Path, rels: Iterable[str | Path]) -> dict[str, str | None]:
    """{rel: sha256 of root/rel} for the relative paths `rels`."""
    return {str(rel): sha256(Path(root) / rel) for rel in rels}


def stale(made_from: Any, root: str | Path, what: str, step: str) -> str | None:
    """None when every file of the record `made_from` is as it was, else the message '<what> was made
    from another <file>: run ./study <step>' (or 'without <file>') (a missing record: made before records or interrupted)."""
    if not isinstance(made_from, dict):
        return f"{what} has no record of its inputs (made by an older ./study or interrupted): run ./study {step}"
    for rel, digest in made_from.items():
        if sha256(Path(root) / rel) != digest:
            source = f"without {rel}" if digest is None else f"from another {rel}"
            return f"{what} was made {source}: run ./study {step}"
    return None
