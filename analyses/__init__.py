"""Analyses of the runs kept in the study's reference folder (layout.reference_dir): one module each, run
from the project folder as `python3 -m analyses.<name> [--config PATH] [--out FILE]`. They use the project's
public functions only, read their runs from the folder the config names (those of the study's material,
core.reference), print their result and write it with the project commit they ran on (analyses.common).
Nothing of the project imports them (tests/test_layers.py)."""
