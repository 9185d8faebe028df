"""The on-disk sweep: manifest, Parquet parts, traces.

Layout of an output folder::

    DIR/manifest.json          spec (normalised), its digest, run count, state
    DIR/part-00001.parquet     rows of finished runs, in the order they finished
    DIR/part-00002.parquet     ...
    DIR/traces/run-0000017.npz full time series of the runs the spec selects

Every file is written to a temporary name in its folder and moved into place
with :func:`os.replace`, so a sweep killed at any instant leaves only complete
parts (plus perhaps a stray ``.tmp`` file, removed on resume).  A run is
finished exactly when its row is in some part; resuming runs the others.
"""

from __future__ import annotations

import datetime as _dt
import json
import os
import re
import sys
import time
from collections.abc import Iterable, Iterator, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from uvms import __version__
from uvms.errors import ConfigError, FileFormatError
from uvms.fileio import atomic_path, write_bytes_atomic
from uvms.validation import decode_utf8

__all__ = ["SweepStore", "read_results", "read_manifest", "warn"]

MANIFEST = "manifest.json"
PART_RE = re.compile(r"^part-(\d{5,})\.parquet$")
#: Leading columns of the table, in this order.
FIXED_COLUMNS = ("run_id", "status", "message", "seed", "attempts", "time", "elapsed")


def warn(message: str) -> None:
    """Print one ``uvms: warning: ...`` line on stderr (damaged parts and the like)."""
    print(f"uvms: warning: {message}", file=sys.stderr, flush=True)


#: Entries every manifest holds, with their types (a manifest lacking one is refused).
_MANIFEST_FIELDS: dict[str, tuple[type[Any], ...]] = {
    "format": (str,),
    "spec_digest": (str,),
    "n_runs": (int,),
    "param_columns": (list,),
    "grid_columns": (list,),
    "spec": (dict,),
}
MANIFEST_FORMAT = "uvms-sweep/1"


def read_manifest(folder: str | os.PathLike[str]) -> dict[str, Any]:
    """Read and check ``manifest.json`` of a sweep folder.

    Parameters
    ----------
    folder : str or path
        The sweep's output folder.

    Returns
    -------
    dict

    Raises
    ------
    ConfigError
        If the folder holds no sweep.
    FileFormatError
        If the manifest cannot be read, is not UTF-8, not JSON, or not a uvms sweep
        manifest (``[]``, ``{}``, another program's file, missing or mistyped entries).
    """
    path = Path(folder) / MANIFEST
    if not path.is_file():
        raise ConfigError("DIR", f"no sweep in {folder} (missing {MANIFEST})")
    hint = "; this folder cannot be resumed: run the sweep again into a new folder"
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise FileFormatError(str(path), None, f"cannot read: {exc.strerror or exc}") from None
    text = decode_utf8(data, str(path), hint)
    try:
        manifest = json.loads(text)
    except json.JSONDecodeError as exc:
        raise FileFormatError(
            str(path), exc.lineno, f"not JSON ({exc.msg}, column {exc.colno}){hint}"
        ) from None
    except RecursionError:
        raise FileFormatError(str(path), None, f"not a sweep manifest (nested too deeply){hint}") from None
    if not isinstance(manifest, dict):
        raise FileFormatError(
            str(path),
            None,
            f"not a sweep manifest (a JSON {type(manifest).__name__}, "
            f'expected an object with "format": "{MANIFEST_FORMAT}"){hint}',
        )
    if manifest.get("format") != MANIFEST_FORMAT:
        got = manifest.get("format")
        raise FileFormatError(
            str(path), None, f"not a uvms sweep manifest (format {got!r}, expected {MANIFEST_FORMAT!r}){hint}"
        )
    for key, types in _MANIFEST_FIELDS.items():
        value = manifest.get(key)
        if not isinstance(value, types) or isinstance(value, bool) or (key == "n_runs" and value < 0):
            raise FileFormatError(
                str(path),
                None,
                f"damaged sweep manifest ({key!r} is "
                f"{'missing' if key not in manifest else repr(value)[:40]}){hint}",
            )
    return manifest


def _reason(exc: BaseException) -> str:
    """Short one-line reason of a read failure (pyarrow's messages are long)."""
    text = " ".join(str(exc).split()) or type(exc).__name__
    text = re.sub(r"^Could not open Parquet input source '[^']*': ", "", text)
    if text.startswith("Parquet magic bytes not found"):
        return "not a Parquet file: truncated or garbage"
    if re.match(r"Parquet file size is 0 bytes", text):
        return "empty file"
    return text[:160]


def _load_part(
    path: Path, columns: Sequence[str] | None = None, n_runs: int | None = None
) -> tuple[pa.Table | None, str | None]:
    """Read a part whole (then keep ``columns``): ``(table, None)`` or ``(None, reason)``."""
    try:
        table = pq.read_table(path)
    except (pa.ArrowException, OSError, ValueError, EOFError) as exc:
        return None, _reason(exc)
    if "run_id" not in table.column_names or "status" not in table.column_names:
        return None, "no run_id/status columns: not a sweep part"
    ids = table.column("run_id")
    if not pa.types.is_integer(ids.type) or ids.null_count:
        return None, f"run_id column of type {ids.type} with {ids.null_count} missing values"
    if n_runs is not None and len(ids):
        values = ids.to_numpy()
        if values.min() < 0 or values.max() >= n_runs:
            return None, f"run ids outside [0, {n_runs})"
    if columns is not None:
        table = table.select([c for c in columns if c in table.column_names])
    return table, None


class SweepStore:
    """A sweep's output folder.

    Parameters
    ----------
    folder : str or path
        The folder (created if missing).
    """

    def __init__(self, folder: str | os.PathLike[str]) -> None:
        self.folder = Path(folder)

    # ------------------------------------------------------------ manifest
    @property
    def manifest_path(self) -> Path:
        """Path of the manifest file."""
        return self.folder / MANIFEST

    def exists(self) -> bool:
        """Whether the folder already holds a sweep."""
        return self.manifest_path.is_file()

    def parts(self) -> list[Path]:
        """Finished part files in number order."""
        if not self.folder.is_dir():
            return []
        found = []
        for p in self.folder.iterdir():
            m = PART_RE.match(p.name)
            if m:
                found.append((int(m.group(1)), p))
        return [p for _, p in sorted(found)]

    def write_manifest(
        self,
        spec_dict: dict[str, Any],
        digest: str,
        n_runs: int,
        param_columns: Sequence[str],
        grid_keys: Sequence[str],
        **state: Any,
    ) -> None:
        """Write (or rewrite) the manifest atomically.

        Parameters
        ----------
        spec_dict : dict
            The normalised spec.
        digest : str
            Its digest.
        n_runs : int
            Number of runs the spec describes.
        param_columns : sequence of str
            Output columns of the varied parameters.
        grid_keys : sequence of str
            Parameter columns that are grid axes (for the success map).
        **state
            Extra entries (``complete``, counts, timings).
        """
        self.folder.mkdir(parents=True, exist_ok=True)
        data = {
            "format": "uvms-sweep/1",
            "uvms_version": __version__,
            "spec_digest": digest,
            "n_runs": int(n_runs),
            "param_columns": list(param_columns),
            "grid_columns": list(grid_keys),
            "spec": spec_dict,
            "updated": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
            **state,
        }
        write_bytes_atomic(self.manifest_path, (json.dumps(data, indent=2, default=str) + "\n").encode())

    def manifest(self) -> dict[str, Any]:
        """The manifest's content."""
        return read_manifest(self.folder)

    def clean_temporaries(self) -> int:
        """Delete ``.tmp`` files left by a killed writer; return how many."""
        count = 0
        for folder in (self.folder, self.folder / "traces"):
            if folder.is_dir():
                for p in folder.iterdir():
                    if p.name.startswith(".") and p.name.endswith(".tmp"):
                        p.unlink(missing_ok=True)
                        count += 1
        return count

    # ----------------------------------------------------------- damage
    def check_part(self, path: Path, n_runs: int | None = None) -> str | None:
        """Why the part ``path`` is unreadable, or ``None`` if it reads whole.

        A part is damaged when Parquet cannot read it completely (empty, truncated,
        garbage) or when it is not a part of a sweep: no integer ``run_id`` column
        without missing values, no ``status`` column, run ids outside ``[0, n_runs)``.
        """
        return _load_part(path, None, n_runs)[1]

    def damaged_parts(self, n_runs: int | None = None) -> list[tuple[Path, str]]:
        """Parts that do not read whole, with the reason of each (see :meth:`check_part`)."""
        out = []
        for p in self.parts():
            reason = self.check_part(p, n_runs)
            if reason is not None:
                out.append((p, reason))
        return out

    def set_aside(self, path: Path) -> Path:
        """Rename a damaged part to ``<name>.damaged-<n>`` (never deleted) and return the new path."""
        n = 1
        while True:
            dest = path.with_name(f"{path.name}.damaged-{n}")
            if not dest.exists():
                break
            n += 1
        os.rename(path, dest)
        return dest

    # -------------------------------------------------------------- reading
    def finished_ids(self) -> np.ndarray:
        """Sorted unique run ids already written (reads only that column).

        Returns
        -------
        numpy.ndarray of int64
        """
        chunks = []
        for p in self.parts():
            try:
                chunks.append(pq.read_table(p, columns=["run_id"]).column("run_id").to_numpy())
            except (pa.ArrowException, OSError, ValueError, EOFError, KeyError) as exc:
                raise FileFormatError(str(p), None, f"unreadable sweep part ({_reason(exc)})") from None
        if not chunks:
            return np.zeros(0, dtype=np.int64)
        return np.unique(np.concatenate(chunks).astype(np.int64))

    def next_part_number(self) -> int:
        """Number of the next part file."""
        parts = self.parts()
        if not parts:
            return 1
        return int(PART_RE.match(parts[-1].name).group(1)) + 1  # type: ignore[union-attr]

    def read(
        self, columns: Sequence[str] | None = None, damaged: list[tuple[Path, str]] | None = None
    ) -> pd.DataFrame:
        """Read every part into one DataFrame sorted by ``run_id``.

        Parameters
        ----------
        columns : sequence of str, optional
            Only these columns (those absent from a part come out as missing).
        damaged : list, optional
            If given, unreadable parts are skipped and appended to it as
            ``(path, reason)``; otherwise the first one raises.

        Returns
        -------
        pandas.DataFrame

        Raises
        ------
        FileFormatError
            For an unreadable part, when ``damaged`` is not given.
        """
        frames: list[pd.DataFrame] = []
        for p in self.parts():
            table, reason = _load_part(p, columns)
            if table is None:
                if damaged is None:
                    raise FileFormatError(str(p), None, f"unreadable sweep part ({reason})")
                damaged.append((p, str(reason)))
                continue
            frames.append(table.to_pandas())
        if not frames:
            return pd.DataFrame(columns=list(columns or FIXED_COLUMNS))
        df = pd.concat(frames, ignore_index=True, sort=False)
        if "run_id" in df:
            # A part is written once per run, but keep the table well-defined anyway.
            df = df.drop_duplicates("run_id", keep="last").sort_values("run_id", kind="stable")
        return df.reset_index(drop=True)

    # -------------------------------------------------------------- writing
    def write_part(self, number: int, rows: Sequence[dict[str, Any]], param_columns: Sequence[str]) -> Path:
        """Write one part atomically.

        Parameters
        ----------
        number : int
            Part number.
        rows : sequence of dict
            Rows (fixed columns, parameters, metrics).
        param_columns : sequence of str
            Parameter columns, placed after the fixed ones.

        Returns
        -------
        pathlib.Path
        """
        metric_cols: list[str] = []
        seen = set(FIXED_COLUMNS) | set(param_columns)
        for row in rows:
            for k in row:
                if k not in seen:
                    seen.add(k)
                    metric_cols.append(k)
        order = list(dict.fromkeys([*FIXED_COLUMNS, *param_columns, *metric_cols]))
        arrays = {}
        for col in order:
            values = [row.get(col) for row in rows]
            if col in metric_cols:
                arrays[col] = pa.array(values, type=pa.float64())
            else:
                arrays[col] = pa.array(values)
        table = pa.table(arrays)
        path = self.folder / f"part-{number:05d}.parquet"
        with atomic_path(path) as tmp:
            pq.write_table(table, tmp)
        return path

    def write_trace(self, run_id: int, arrays: dict[str, np.ndarray]) -> Path:
        """Save one run's full time series as ``traces/run-NNNNNNN.npz``.

        Parameters
        ----------
        run_id : int
            The run.
        arrays : dict of numpy.ndarray
            Time series by name.

        Returns
        -------
        pathlib.Path
        """
        folder = self.folder / "traces"
        folder.mkdir(parents=True, exist_ok=True)
        path = folder / f"run-{int(run_id):07d}.npz"
        with atomic_path(path) as tmp, open(tmp, "wb") as fh:
            # the stub types the keywords as allow_pickle's bool too; they are series names
            np.savez(fh, **arrays)  # type: ignore[arg-type]
        return path


class PartWriter:
    """Buffer finished rows and write them as parts by size or by age.

    Parameters
    ----------
    store : SweepStore
        Where to write.
    param_columns : sequence of str
        Parameter columns.
    chunk_rows : int
        Write a part when this many rows are buffered.
    flush_seconds : float
        Or when the oldest buffered row is this old.
    """

    def __init__(
        self,
        store: SweepStore,
        param_columns: Sequence[str],
        chunk_rows: int = 1000,
        flush_seconds: float = 10.0,
    ) -> None:
        self.store = store
        self.param_columns = tuple(param_columns)
        self.chunk_rows = max(1, int(chunk_rows))
        self.flush_seconds = float(flush_seconds)
        self.number = store.next_part_number()
        self.rows: list[dict[str, Any]] = []
        self.since = time.monotonic()
        self.written = 0

    def add(self, rows: Iterable[dict[str, Any]]) -> None:
        """Buffer rows and write a part if the buffer is full or old."""
        if not self.rows:
            self.since = time.monotonic()
        self.rows.extend(rows)
        if time.monotonic() - self.since >= self.flush_seconds:
            self.flush()
        elif len(self.rows) >= self.chunk_rows:
            self.flush(full_only=True)

    def tick(self) -> None:
        """Write the buffer if it has grown old (call while waiting)."""
        if self.rows and time.monotonic() - self.since >= self.flush_seconds:
            self.flush()

    def flush(self, full_only: bool = False) -> None:
        """Write the buffer as parts of ``chunk_rows`` rows.

        Parameters
        ----------
        full_only : bool
            Keep a last incomplete part in the buffer (it waits for more rows).
        """
        while self.rows and (not full_only or len(self.rows) >= self.chunk_rows):
            chunk, self.rows = self.rows[: self.chunk_rows], self.rows[self.chunk_rows :]
            self.store.write_part(self.number, chunk, self.param_columns)
            self.number += 1
            self.written += len(chunk)
        if not full_only or not self.rows:
            self.since = time.monotonic()


def read_results(folder: str | os.PathLike[str], columns: Sequence[str] | None = None) -> pd.DataFrame:
    """Read a sweep's table: one row per finished run, sorted by ``run_id``.

    Parameters
    ----------
    folder : str or path
        The sweep's output folder.
    columns : sequence of str, optional
        Only these columns.

    Returns
    -------
    pandas.DataFrame
    """
    store = SweepStore(folder)
    read_manifest(folder)
    return store.read(columns)


def iter_parts(folder: str | os.PathLike[str]) -> Iterator[pd.DataFrame]:
    """Yield the parts of a sweep one at a time (for tables too big to hold).

    Parameters
    ----------
    folder : str or path
        The sweep's output folder.

    Yields
    ------
    pandas.DataFrame
    """
    for p in SweepStore(folder).parts():
        table, reason = _load_part(p)
        if table is None:
            raise FileFormatError(str(p), None, f"unreadable sweep part ({reason})")
        yield table.to_pandas()
