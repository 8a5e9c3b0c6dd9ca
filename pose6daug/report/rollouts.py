"""Rollout tables in and out of the report's command lines: read (one ``.parquet`` per policy, training seed, object
and seed, as rule ``rollout`` writes them) and named (``--rollouts``, or ``-`` for a list on stdin)."""

from __future__ import annotations

import sys
from pathlib import Path

import pandas as pd


def load_rollouts(paths: list[str | Path]) -> pd.DataFrame:
    """Exactly the rollout tables ``paths`` (each ``.../{policy}/{train_seed}/{object}/{seed}.parquet``), nothing
    else: the workflow passes the files of the current config, so a stale table left in ``results/rollouts`` (an
    object, seed or policy no longer configured) never enters a table.  Read in path order, so tables do not depend
    on the order of the arguments."""
    paths = [Path(p) for p in sorted(set(map(str, paths)))]  # in path order, whatever order they came in
    if not paths:
        raise ValueError("no rollout tables given")
    missing = [str(p) for p in paths if not p.is_file()]
    if missing:
        raise FileNotFoundError(f"rollout tables missing: {missing[:5]}{' ...' if len(missing) > 5 else ''}")
    frames = []
    for p in paths:
        if len(p.parts) < 4 or not p.parts[-3].isdigit() or p.suffix != ".parquet":
            raise ValueError(f"{p}: not a rollout table ({{policy}}/{{train_seed}}/{{object}}/{{seed}}.parquet)")
        d = pd.read_parquet(p, use_threads=False)  # small tables; no thread pool left running at exit
        d["policy"], d["train_seed"] = p.parts[-4], int(p.parts[-3])
        frames.append(d)
    return pd.concat(frames, ignore_index=True)


def add_rollouts_argument(ap, whose: str = "") -> None:
    """The ``--rollouts`` option of the report's command lines (read with :func:`rollout_paths`)."""
    ap.add_argument(
        "--rollouts",
        nargs="+",
        required=True,
        help=f"{whose}rollout tables ({{policy}}/{{train_seed}}/{{obj}}/{{seed}}.parquet); '-' reads their paths from stdin",
    )


def rollout_paths(args: list[str], stdin=None) -> list[str]:
    """The rollout tables named on a command line: file paths, and ``-`` for a list read from stdin (one path per
    line), which is how the rules pass thousands of them (a pipe from the shell's ``printf`` builtin has no
    argument-length limit)."""
    out = []
    for a in args:
        if a == "-":
            out += [line.strip() for line in (stdin or sys.stdin).read().splitlines() if line.strip()]
        else:
            out.append(a)
    return out
