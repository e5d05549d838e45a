"""The study one command works on: the checked config, the profile and its results folder's Paths,
made once at the entry (cli.main) from --config / --results (or $STUDY_CONFIG / $STUDY_RESULTS)."""
from dataclasses import dataclass
from pathlib import Path

from core import layout
from core.config import Config, load


@dataclass(frozen=True)
class Study:
    """config: core.config.load's checked config; profile: --profile ('' for a command without one:
    paths.root is then the results root); paths: the files of results/<profile>."""
    config: Config
    profile: str
    paths: layout.Paths

    @classmethod
    def open(cls, config_path: str | Path | None, results: str | Path, profile: str | None) -> "Study":
        """The study of the config file `config_path` (None: config/study.toml), results root `results`."""
        return cls(load(config_path), profile or "", layout.Paths(Path(results) / (profile or "")))

    @property
    def tables_dir(self) -> Path:
        """The folder whose batch/ tables hold the runs the profile's analysis counts (layout.tables_dir)."""
        return layout.tables_dir(self.config, self.profile, self.paths.root)
