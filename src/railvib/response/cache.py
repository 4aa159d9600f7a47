"""On-disk cache of track kernels, shared between processes.

A kernel depends only on the track, the damping model, the sampling and the band, and costs
seconds to build; a sweep of thousands of passages over one track needs it once. Entries are
keyed by a hash of those inputs in canonical form: every float is rounded to 12 significant
digits before hashing, so that a sample rate computed as ``9999.999999999998`` Hz finds the
kernel built at ``10000`` Hz.

Layout: one ``<key>.npz`` file per kernel (arrays and a JSON description, read without pickle)
in :func:`cache_dir`. Writes go to a temporary file in the same folder and are renamed into
place (atomic on POSIX and Windows), so a reader never sees half a file. A per-key lock file
(``fcntl.flock``, released by the OS when its process dies) makes a second process that asks for
the same kernel wait for the first one's build and read it, instead of building it again. After
each write the least recently used entries are removed until the folder is below its size limit.

Environment
-----------
``RAILVIB_CACHE_DIR``
    Folder of the cache (default: the user cache folder of :mod:`platformdirs`, ``kernels``
    inside it). ``off`` disables the disk cache.
``RAILVIB_CACHE_MAX_SIZE``
    Size limit, bytes or with a ``kB``/``MB``/``GB`` suffix (default ``2GB``).
"""

from __future__ import annotations

import contextlib
import dataclasses
import hashlib
import json
import math
import os
import tempfile
import time
from pathlib import Path

import numpy as np

__all__ = ["cache_dir", "cache_max_size", "canonical", "cache_key", "KernelCache", "default_cache"]

#: Version of the kernel algorithm and file layout; part of every key (bump on any change).
FORMAT = 2
_DEFAULT_MAX_SIZE = 2 * 1000**3
_SIGNIFICANT = 12  # digits kept of every float in a key
_STALE_TEMP = 3600.0  # [s] age after which a temporary file is a dead writer's leftover
_UNITS = {"": 1, "b": 1, "kb": 1000, "mb": 1000**2, "gb": 1000**3, "kib": 1024, "mib": 1024**2, "gib": 1024**3}


def cache_dir() -> Path | None:
    """Folder of the kernel cache, or None when ``RAILVIB_CACHE_DIR=off``."""
    env = os.environ.get("RAILVIB_CACHE_DIR")
    if env is not None and env.strip().lower() in ("off", "none", "0", ""):
        return None
    if env:
        return Path(env).expanduser()
    import platformdirs

    return Path(platformdirs.user_cache_dir("railvib", appauthor=False)) / "kernels"


def cache_max_size() -> int:
    """Size limit of the cache [bytes] from ``RAILVIB_CACHE_MAX_SIZE`` (default 2 GB)."""
    from railvib._validation import RailvibInputError

    text = os.environ.get("RAILVIB_CACHE_MAX_SIZE", "").strip().lower().replace(" ", "")
    if not text:
        return _DEFAULT_MAX_SIZE
    number = text.rstrip("kmgib")
    unit = text[len(number) :]
    try:
        value = float(number) * _UNITS[unit]
    except (KeyError, ValueError):
        value = math.nan
    if not (math.isfinite(value) and value >= 0):
        raise RailvibInputError("RAILVIB_CACHE_MAX_SIZE", text, "a size such as 2GB, 500MB or a number of bytes")
    return int(value)


def canonical(value):
    """A JSON-ready, float-noise-free form of ``value`` for hashing.

    Floats keep 12 significant digits (``-0.0`` becomes ``0.0``); dataclasses become their type
    name and fields; mappings are sorted; tuples and lists, numpy scalars and arrays are lists.
    """
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return value
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        v = float(value)
        if not math.isfinite(v):
            return repr(v)
        return float(f"{v:.{_SIGNIFICANT}g}") + 0.0
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        fields = {f.name: canonical(getattr(value, f.name)) for f in dataclasses.fields(value)}
        return {"__type__": type(value).__qualname__, **fields}
    if isinstance(value, dict):
        return {str(k): canonical(v) for k, v in sorted(value.items(), key=lambda kv: str(kv[0]))}
    if isinstance(value, (list, tuple, np.ndarray)):
        return [canonical(v) for v in value]
    raise TypeError(f"cannot key a kernel on a {type(value).__name__}")


def cache_key(params: dict) -> str:
    """SHA-256 (32 hex digits) of the canonical form of ``params`` and :data:`FORMAT`."""
    text = json.dumps({"format": FORMAT, **canonical(params)}, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:32]


@contextlib.contextmanager
def _locked(path: Path):
    """Exclusive advisory lock on ``path`` (no-op where ``fcntl`` is missing)."""
    try:
        import fcntl
    except ImportError:  # Windows: atomic rename still keeps every entry whole
        yield
        return
    with open(path, "a") as fh:
        fcntl.flock(fh, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(fh, fcntl.LOCK_UN)


class KernelCache:
    """A folder of kernel entries with a size limit (least recently used evicted first).

    Parameters
    ----------
    directory : path-like
        Folder of the entries (created on first write).
    max_size : int
        Size limit [bytes]; the newest entry is kept even when it alone exceeds it.
    """

    def __init__(self, directory, max_size: int = _DEFAULT_MAX_SIZE):
        self.directory = Path(directory)
        self.max_size = int(max_size)

    def _path(self, key: str) -> Path:
        return self.directory / f"{key}.npz"

    def load(self, key: str):
        """``(arrays, meta)`` of an entry, or None; marks it as recently used."""
        path = self._path(key)
        try:
            with np.load(path, allow_pickle=False) as data:
                arrays = {name: data[name] for name in data.files if name != "__meta__"}
                meta = json.loads(str(data["__meta__"]))
        except (OSError, ValueError, KeyError, EOFError):  # absent, or unreadable: rebuild
            return None
        with contextlib.suppress(OSError):
            os.utime(path)
        return arrays, meta

    def store(self, key: str, arrays: dict, meta: dict) -> Path:
        """Write an entry atomically (temporary file, then rename) and evict down to the limit."""
        self.directory.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{key}.", suffix=".tmp", dir=self.directory)
        try:
            with os.fdopen(fd, "wb") as fh:
                np.savez(fh, __meta__=np.array(json.dumps(meta, sort_keys=True)), **arrays)
            os.replace(tmp, self._path(key))
        except BaseException:
            with contextlib.suppress(OSError):
                os.unlink(tmp)
            raise
        self.evict(keep=key)
        return self._path(key)

    def get_or_build(self, key: str, build):
        """``(arrays, meta, hit)``: the entry, built by ``build() -> (arrays, meta)`` if absent.

        Concurrent callers with the same key: the first builds under the key's lock, the others
        wait for it and read its entry.
        """
        found = self.load(key)
        if found is not None:
            return (*found, True)
        self.directory.mkdir(parents=True, exist_ok=True)
        with _locked(self.directory / f"{key}.lock"):
            found = self.load(key)  # built by another process while we waited
            if found is not None:
                return (*found, True)
            arrays, meta = build()
            self.store(key, arrays, meta)
        return arrays, meta, False

    def entries(self) -> list[dict]:
        """Entries, most recently used first: key, path, size [bytes], last use [s since epoch], meta."""
        out: list[dict] = []
        if not self.directory.is_dir():
            return out
        for path in self.directory.glob("*.npz"):
            stat: os.stat_result | None
            try:
                stat = path.stat()
                with np.load(path, allow_pickle=False) as data:
                    meta = json.loads(str(data["__meta__"]))
            except (OSError, ValueError, KeyError, EOFError):
                meta = {}
                stat = path.stat() if path.exists() else None
            if stat is not None:
                out.append(
                    {"key": path.stem, "path": path, "size": stat.st_size, "last_used": stat.st_mtime, "meta": meta}
                )
        return sorted(out, key=lambda e: e["last_used"], reverse=True)

    def size(self) -> int:
        """Total size of the entries [bytes]."""
        return sum(e["size"] for e in self.entries())

    def evict(self, keep: str | None = None) -> int:
        """Remove least recently used entries until the total is below the limit; returns how many.

        Also removes temporary files left by writers that died more than an hour ago.
        """
        now = time.time()
        for tmp in self.directory.glob(".*.tmp"):
            with contextlib.suppress(OSError):
                if now - tmp.stat().st_mtime > _STALE_TEMP:
                    tmp.unlink()
        entries = self.entries()
        total = sum(e["size"] for e in entries)
        removed = 0
        for entry in reversed(entries):  # oldest first
            if total <= self.max_size:
                break
            if entry["key"] == keep:
                continue
            with contextlib.suppress(OSError):
                entry["path"].unlink()
                total -= entry["size"]
                removed += 1
        return removed

    def clear(self) -> int:
        """Remove every entry (and lock and temporary files); returns the number of entries."""
        n = 0
        if not self.directory.is_dir():
            return n
        for path in self.directory.iterdir():
            if path.suffix in (".npz", ".lock", ".tmp"):
                with contextlib.suppress(OSError):
                    path.unlink()
                    n += path.suffix == ".npz"
        return n


def default_cache() -> KernelCache | None:
    """The cache in :func:`cache_dir` with :func:`cache_max_size`, or None when disabled."""
    directory = cache_dir()
    return None if directory is None else KernelCache(directory, cache_max_size())
