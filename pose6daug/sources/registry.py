"""The registry of episode sources: the one place that says which kinds of ``episodes.<id>`` entry the workflow
takes, how an entry's kind is known, and which command line and rule turn it into an episode folder.

The configuration's check (:mod:`pose6daug.plan.config`: the schema's ``episodes`` branches carry each kind as
their ``title``), the planning (:mod:`pose6daug.plan.jobs`) and the rules (``rules/episodes.smk``: rule ``episode``
matches the expert's ids, rule ``import_episode`` every other kind's) read this table; ``tests/test_sources.py`` checks that the schema, this table and the
Snakefile's rules agree.  Adding a source means one entry here, its module under ``pose6daug/sources/`` (a command
line ``--spec JSON --out DIR`` that writes one episode folder in the contract, DESIGN.md section 3, atomically)
and its branch of the schema; rule ``import_episode`` runs every source made outside the project's scene, its input
the file or folder the entry's key names.

This module imports nothing heavy: the Snakefile reads it at parse time.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Source:
    kind: str  # the schema branch's title and the name the planning uses
    key: str | None  # the key that marks an entry of this kind, naming the file or folder it is made from (None:
    # the kind of an entry with no other's key)
    module: str  # ``python -m <module> --spec JSON --out DIR`` writes one episode folder
    rule: str  # the rule that runs it: ``import_episode`` (through ``python -m pose6daug.sources <kind>``) for
    # every source made outside the project's scene
    in_scene: bool  # recorded in the project's scene: its object is a library entry, simulated baselines replay it
    doc: str


SOURCES: dict[str, Source] = {
    s.kind: s
    for s in (
        Source(
            "expert", None, "pose6daug.sources.expert", "episode", in_scene=True,
            doc="the scripted expert in the project's Counter-to-Cabinet scene: {object, seed}",
        ),
        Source(
            "folder", "path", "pose6daug.sources.folder", "import_episode", in_scene=False,
            doc="an episode folder in the contract made elsewhere (any simulator, a calibrated RGB-D rig): {path}",
        ),
        Source(
            "hdf5", "hdf5", "pose6daug.sources.hdf5", "import_episode", in_scene=False,
            doc="a demo of a robosuite, robomimic or MimicGen HDF5 file, replayed in its own model: {hdf5, demo}",
        ),
    )
}  # fmt: skip


def source_kind(spec: dict) -> str:
    """The kind of one ``episodes.<id>`` entry: the first source whose key it has, else the keyless one."""
    for s in SOURCES.values():
        if s.key is not None and s.key in spec:
            return s.kind
    return next(s.kind for s in SOURCES.values() if s.key is None)


def get_source(kind: str) -> Source:
    try:
        return SOURCES[kind]
    except KeyError:
        raise ValueError(f"unknown episode source {kind!r}; known: {', '.join(SOURCES)}") from None
