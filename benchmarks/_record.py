"""What the benchmark scripts share: the commit a result was measured at, and printing and writing it."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path


def git(repo: Path, *args: str) -> str:
    return subprocess.run(["git", "-C", str(repo), *args], capture_output=True, text=True).stdout.strip()


def emit(out: dict, path: str | None) -> None:
    """Print ``out`` as JSON, and write it to ``path`` when one is given."""
    text = json.dumps(out, indent=1)
    if path:
        Path(path).write_text(text + "\n")
    print(text)


def provenance(run: Path) -> dict:
    """The run measured and the code that measured it: the run's folder, the commit its results were made at (when
    it is a checkout), and this checkout's commit and whether its tree was clean."""
    here = Path(__file__).resolve().parent
    return {"dir": str(run), "results_made_at": git(run, "rev-parse", "HEAD") or None,
            "commit": git(here, "rev-parse", "HEAD"), "dirty": bool(git(here, "status", "--porcelain"))}  # fmt: skip
