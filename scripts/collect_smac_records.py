"""Copy the small record of a ``depp reproduce smac`` folder into the repository.

Usage: ``python scripts/collect_smac_records.py RESULTS_DIR DEST_DIR``

For every trial folder under ``RESULTS_DIR/trials`` it copies ``config.json``, ``learning_curve.csv``
and, for finished trials, ``results.json`` to ``DEST_DIR/trials/<trial>/``; and the report
(``smac.md``, ``smac.json``, ``curves/*.png``) to ``DEST_DIR``. Models, checkpoints and logs stay
behind: the record is what ``docs/fidelity.md`` cites, a few kB per run. Paths inside
``results.json`` that point into the trial's own folder are written relative to it, so the record
names no folder of the machine it ran on. ``--relative-only DIR`` does that to the records
already under DIR.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import sys
import tempfile
from pathlib import Path

TRIAL_FILES = ("config.json", "learning_curve.csv", "results.json")
REPORT_FILES = ("smac.md", "smac.json")


def _relative(value: object, trial_name: str) -> object:
    """``value`` with every string that points into ``.../trials/<trial_name>/`` cut to the part after it."""
    marker = f"/trials/{trial_name}/"
    if isinstance(value, str) and marker in value:
        return value.split(marker, 1)[1]
    if isinstance(value, dict):
        return {k: _relative(v, trial_name) for k, v in value.items()}
    if isinstance(value, list):
        return [_relative(v, trial_name) for v in value]
    return value


def write_relative_results(source: Path, target: Path, trial_name: str) -> None:
    """Copy ``results.json`` with the trial's own paths made relative (written atomically)."""
    data = _relative(json.loads(source.read_text()), trial_name)
    fd, tmp = tempfile.mkstemp(dir=target.parent, suffix=".tmp")
    with os.fdopen(fd, "w") as fh:
        json.dump(data, fh, indent=1)
        fh.write("\n")
    os.replace(tmp, target)


def collect(results: Path, dest: Path) -> int:
    """Copy the records; returns the number of trial folders copied."""
    trials = sorted(p for p in (results / "trials").glob("*") if p.is_dir())
    for trial in trials:
        target = dest / "trials" / trial.name
        target.mkdir(parents=True, exist_ok=True)
        for name in TRIAL_FILES:
            if name == "results.json" and (trial / name).is_file():
                write_relative_results(trial / name, target / name, trial.name)
            elif (trial / name).is_file():
                shutil.copy2(trial / name, target / name)
    for name in REPORT_FILES:
        if (results / name).is_file():
            shutil.copy2(results / name, dest / name)
    if (results / "curves").is_dir():
        (dest / "curves").mkdir(parents=True, exist_ok=True)
        for png in sorted((results / "curves").glob("*.png")):
            shutil.copy2(png, dest / "curves" / png.name)
    return len(trials)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("results", type=Path, nargs="?", help="a depp reproduce smac --out folder")
    parser.add_argument("dest", type=Path, nargs="?", help="where the record goes, e.g. docs/fidelity/smac-runs/<name>")
    parser.add_argument("--relative-only", type=Path, default=None, metavar="DIR", help="only rewrite the records under DIR")
    args = parser.parse_args(argv)
    if args.relative_only is not None:
        files = sorted(args.relative_only.glob("**/trials/*/results.json"))
        for path in files:
            write_relative_results(path, path, path.parent.name)
        print(f"rewrote {len(files)} results.json under {args.relative_only}")
        return 0
    if args.results is None or args.dest is None:
        parser.error("RESULTS and DEST are required (or --relative-only DIR)")
    if not (args.results / "trials").is_dir():
        print(f"collect_smac_records: {args.results} has no trials/ folder", file=sys.stderr)
        return 2
    count = collect(args.results, args.dest)
    print(f"copied the records of {count} trial(s) to {args.dest}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
