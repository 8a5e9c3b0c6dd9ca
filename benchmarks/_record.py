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
