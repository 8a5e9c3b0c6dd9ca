"""Atomic outputs (a job that dies leaves no file or folder that looks complete), fast lossless ``.npz`` frames,
the per-episode job record and content fingerprints of input folders."""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import shutil
import time
import uuid
import zipfile
import zlib
from pathlib import Path

import numpy as np

try:  # ISA-L's deflate: the same streams as zlib's (any zip reader, np.load included), several times faster
    from isal import isal_zlib as _deflate
except ImportError:  # pragma: no cover - an environment without isal writes the same files with zlib, slower
    _deflate = zlib


@contextlib.contextmanager
def atomic(final: str | os.PathLike, folder: bool = False):
    """Yield a temporary sibling path of ``final`` to write it at; on success the temporary file or folder replaces
    ``final`` in one rename (an existing folder is removed first), on error it is removed and the error re-raised.

    The temporary name, ``.{name}.tmp-<unique>{suffix}``, is hidden and keeps ``final``'s suffix, so writers that
    infer the format from it (``to_parquet``, ``h5py``, video encoders) work unchanged.  With ``folder`` the
    temporary folder is created; otherwise nothing exists at the path until the caller makes it (a file, or a
    folder that its writer insists on creating itself)."""
    final = Path(final)
    final.parent.mkdir(parents=True, exist_ok=True)
    tmp = final.parent / f".{final.name}.tmp-{os.getpid()}-{uuid.uuid4().hex[:8]}{final.suffix}"
    if folder:
        tmp.mkdir(mode=0o755)
    try:
        yield tmp
        if final.is_dir() and not final.is_symlink() and tmp.is_dir():
            shutil.rmtree(final)
        os.replace(tmp, final)
    except BaseException:
        if tmp.is_dir() and not tmp.is_symlink():
            shutil.rmtree(tmp, ignore_errors=True)
        else:
            tmp.unlink(missing_ok=True)
        raise


def atomic_write_text(path: str | os.PathLike, text: str) -> None:
    """Write a text file through a temporary file and a rename."""
    with atomic(path) as tmp:
        tmp.write_text(text)


def write_json(path: str | os.PathLike, obj) -> None:
    """Write JSON through a temporary file and a rename."""
    atomic_write_text(path, json.dumps(obj, indent=2, sort_keys=True) + "\n")


def read_json(path: str | os.PathLike) -> dict:
    path = Path(path)
    try:
        return json.loads(path.read_text())
    except FileNotFoundError:
        raise FileNotFoundError(f"{path}: file not found") from None
    except json.JSONDecodeError as e:
        raise ValueError(f"{path}: not valid JSON ({e})") from None


JOB_FILE = "job.json"


def write_job(folder: str | os.PathLike, method: str, valid: bool, t0: float, reasons=()) -> dict:
    """``job.json``, the last file of every method's atomic output folder: the method, whether the episode is valid
    and why not, and the CPU seconds (``time.process_time()``) from ``t0``, the start of this episode's work, to
    now, so everything written before it is charged."""
    record = {
        "method": method,
        "valid": bool(valid),
        "cpu_seconds": time.process_time() - t0,
        "reasons": [str(r) for r in reasons],
    }
    write_json(Path(folder) / JOB_FILE, record)
    return record


def read_job(folder: str | os.PathLike) -> dict | None:
    """The ``job.json`` of a method's output folder, its fields checked (an error names the file and the field), or
    None for a folder no method made (a source episode).  The one reader of a method's verdict on its episode."""
    path = Path(folder) / JOB_FILE
    if not path.exists():
        return None
    rec = read_json(path)
    for key, kind in (("method", str), ("valid", bool), ("cpu_seconds", (int, float)), ("reasons", list)):
        if not isinstance(rec.get(key), kind):
            raise ValueError(f"{path}: field {key!r} missing or not {getattr(kind, '__name__', kind)}")
    return rec


def folder_fingerprint(folder: str | os.PathLike) -> str:
    """A content fingerprint of the files under ``folder`` (dot-files left out): an ``.npz`` by its members' CRC-32
    and sizes, read from the zip directory without inflating anything, every other file by its SHA-256; a few
    milliseconds for an episode folder.  Equal fingerprints: the same names and (but for a CRC-32 collision) the
    same contents."""
    folder = Path(folder)
    h = hashlib.sha256()
    for p in sorted(folder.rglob("*")):
        rel = p.relative_to(folder)
        if not p.is_file() or any(part.startswith(".") for part in rel.parts):
            continue
        h.update(f"{rel.as_posix()}\0".encode())
        if p.suffix == ".npz" and zipfile.is_zipfile(p):
            with zipfile.ZipFile(p) as zf:
                h.update("".join(f"{i.filename}:{i.CRC}:{i.file_size};" for i in zf.infolist()).encode())
        else:
            with open(p, "rb") as f:
                h.update(hashlib.file_digest(f, "sha256").digest())
    return h.hexdigest()


def _time_major(arr: np.ndarray) -> bool:
    """Float frames ``(T, H, W)`` that mostly repeat from one frame to the next (a fixed camera's depth): stored
    time-fastest (Fortran order), where deflate's 32 KB window sees the repeats; about 5x smaller, and faster."""
    if arr.ndim != 3 or arr.dtype.kind != "f" or len(arr) < 2:
        return False
    t = np.arange(0, len(arr) - 1, max(1, (len(arr) - 1) // 16))
    return bool(np.mean(arr[t + 1] == arr[t]) >= 0.5)


def save_npz(path: str | os.PathLike, compresslevel: int = 1, **arrays: np.ndarray) -> None:
    """A compressed ``.npz`` that ``np.load`` reads as any other (each array a deflated ``.npy``), written with
    ISA-L's deflate (``compresslevel`` 0-3; zlib's level 1 is about 4x slower for the same size), lossless.  Float
    frames that mostly repeat over time are stored in Fortran order (see ``_time_major``); ``load_npz`` returns
    C-ordered arrays."""
    with zipfile.ZipFile(path, "w", compression=zipfile.ZIP_DEFLATED) as zf:
        for name, arr in arrays.items():
            arr = np.asarray(arr)
            if _time_major(arr):
                arr = np.asfortranarray(arr)
            if arr.dtype.hasobject:
                raise ValueError(f"{path}: array {name!r} holds Python objects")
            with zf.open(f"{name}.npy", "w", force_zip64=True) as f:
                # zipfile deflates through this attribute (CPython's _ZipWriteFile); were it renamed, zlib would
                # write the same format
                f._compressor = _deflate.compressobj(min(compresslevel, 3), zlib.DEFLATED, -15)
                header = np.lib.format.header_data_from_array_1_0(arr)
                np.lib.format.write_array_header_1_0(f, header)
                data = np.ascontiguousarray(arr.T if header["fortran_order"] else arr)  # no copy when contiguous
                f.write(np.ravel(data).view(np.uint8))


def load_npz(path: str | os.PathLike, keys: list[str] | tuple[str, ...] | None = None) -> dict[str, np.ndarray]:
    """The arrays of an ``.npz`` (all, or ``keys``; C-ordered), never unpickling anything, inflated with ISA-L
    (about 2x faster than zlib); an error names the file and the problem: not found, not readable as ``.npz``
    (corrupt, truncated), or an array missing."""
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"{path}: file not found")
    try:
        with zipfile.ZipFile(path) as zf:
            members = {n.removesuffix(".npy"): zf.getinfo(n) for n in zf.namelist()}
            missing = [k for k in (keys or ()) if k not in members]
            if missing:
                raise KeyError(f"{path}: missing arrays {missing} (has {sorted(members)})")
            out = {}
            for k in keys or members:
                with zf.open(members[k]) as f:
                    if members[k].compress_type == zipfile.ZIP_DEFLATED:
                        f._decompressor = _deflate.decompressobj(-15)  # as in save_npz: zlib's if renamed
                    arr = np.lib.format.read_array(f, allow_pickle=False)
                    out[k] = arr if arr.flags.c_contiguous else arr.copy(order="C")
            return out
    except KeyError as e:
        raise ValueError(e.args[0]) from None
    except (zipfile.BadZipFile, OSError, ValueError, EOFError, zlib.error, _deflate.error) as e:
        raise ValueError(f"{path}: cannot be read as .npz ({type(e).__name__}: {e})") from None
