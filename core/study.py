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

    def sibling(self, profile: str) -> "Study":
        """The study of another profile of the same config, under the same results root (Paths.sibling)."""
        return Study(self.config, profile, self.paths.sibling(profile))

    @property
    def calibrates_sequentially(self) -> bool:
        """Does the profile calibrate sequentially ([profiles.P] calibration = "sequential")?"""
        return self.config["profiles"][self.profile]["calibration"] == "sequential"

    @property
    def tables_dir(self) -> Path:
        """The folder whose batch/ tables hold the runs the profile's analysis counts: calibrate/ for a
        profile calibrating sequentially once ./study calibrate wrote its tables, else the results folder
        (the Latin hypercube of ./study design, which any profile may run)."""
        cal = self.paths.calibrate
        return cal if self.calibrates_sequentially and (cal / layout.BATCH).is_dir() else self.paths.root
