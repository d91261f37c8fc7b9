"""Writing results safely: strict JSON, atomic files, all-or-none output folders, output paths checked up front.

* :func:`dumps` writes strict JSON (RFC 8259): NaN and infinities become ``null``, NumPy scalars and arrays plain
  numbers and lists, so that any JSON parser reads every file walker writes. :func:`loads` is the matching strict
  reader (it refuses ``NaN``, ``Infinity`` and duplicate keys).
* :func:`atomic_write` writes a file under a temporary name in the same folder, flushes it to disk and renames it
  into place: a rename is atomic, so a reader (or a process killed half-way) sees the whole file or the old one,
  never a part. A failed write (a full disk) removes its temporary file and raises :class:`OutputError` naming the
  path.
* :func:`staged_outputs` does the same for the several files of one run (a log, a figure, a summary): they are
  written into a hidden staging folder inside the output folder and moved into place only when all of them were
  written, so a full disk leaves the folder as it was.
* :func:`prepare_out_dir` and :func:`prepare_out_file` check an ``--out`` before anything is simulated: an empty
  path, a file where a folder is wanted (or the reverse), a folder that cannot be created or written.
"""

from __future__ import annotations

import functools
import json
import math
import os
import shutil
import tempfile
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from walker.errors import DataError, OutputError


def jsonable(obj: Any) -> Any:
    """``obj`` as plain JSON values: non-finite floats become None, NumPy values Python ones, tuples lists."""
    if obj is None or isinstance(obj, bool | str):
        return obj
    if isinstance(obj, int):
        return int(obj)
    if isinstance(obj, float):
        return float(obj) if math.isfinite(obj) else None
    if isinstance(obj, Mapping):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [jsonable(v) for v in obj]
    if isinstance(obj, Path):
        return str(obj)
    import numpy as np

    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, np.floating):
        return jsonable(float(obj))
    if isinstance(obj, np.ndarray):
        return jsonable(obj.tolist())
    raise TypeError(f"not JSON serialisable: {type(obj).__name__} ({obj!r})")


def dumps(obj: Any, **kwargs: Any) -> str:
    """Strict JSON text of ``obj`` (see :func:`jsonable`); keyword arguments go to :func:`json.dumps`."""
    return json.dumps(jsonable(obj), allow_nan=False, **kwargs)


def _refuse_constant(name: str) -> Any:
    raise ValueError(f"{name} is not JSON (strict JSON has no NaN or infinities)")


def _no_duplicates(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in pairs:
        if key in out:
            raise ValueError(f"duplicate key {key!r}")
        out[key] = value
    return out


def loads(text: str | bytes) -> Any:
    """Parse strict JSON: ``NaN``, ``Infinity`` and duplicate keys raise :class:`ValueError`."""
    return json.loads(text, parse_constant=_refuse_constant, object_pairs_hook=_no_duplicates)


def describe(exc: OSError) -> str:
    """``path: reason`` of an OS error (``No space left on device``, ``Permission denied``)."""
    reason = exc.strerror or str(exc)
    return f"{exc.filename}: {reason}" if exc.filename else reason


def _write_fully(path: Path, fh: Any, payload: bytes) -> None:
    """The one place file contents are written (``fh``, a temporary file for ``path``; the fault tests make it
    fail as a full disk would)."""
    fh.write(payload)
    fh.flush()
    os.fsync(fh.fileno())


@functools.cache
def _file_mode() -> int:
    """The mode an ordinary new file gets (0666 less the umask): temporary files are created 0600."""
    umask = os.umask(0)
    os.umask(umask)
    return 0o666 & ~umask


def atomic_write(path: str | os.PathLike[str], payload: bytes | str) -> Path:
    """Write ``payload`` to ``path`` atomically (whole or not at all); :class:`OutputError` names the path."""
    path = Path(path)
    data = payload.encode() if isinstance(payload, str) else payload
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    except OSError as exc:
        raise OutputError(f"cannot write {path}: {exc.strerror or exc}") from None
    try:
        with os.fdopen(fd, "wb") as fh:
            os.fchmod(fh.fileno(), _file_mode())
            _write_fully(path, fh, data)
        os.replace(tmp, path)
    except OSError as exc:
        _remove(Path(tmp))
        raise OutputError(f"cannot write {path}: {exc.strerror or exc}") from None
    except BaseException:
        _remove(Path(tmp))
        raise
    return path


def write_json(path: str | os.PathLike[str], obj: Any, **kwargs: Any) -> Path:
    """``obj`` as strict JSON (indented, sorted keys, a final newline), written atomically."""
    kwargs = {"indent": 2, "sort_keys": True, **kwargs}
    return atomic_write(path, dumps(obj, **kwargs) + "\n")


def read_json(path: str | os.PathLike[str], what: str = "JSON file") -> Any:
    """A strict JSON file; missing, empty, unreadable or malformed files raise :class:`DataError` naming it."""
    path = Path(path)
    try:
        text = path.read_bytes()
    except FileNotFoundError:
        raise DataError(f"{what} not found: {path}") from None
    except OSError as exc:
        raise DataError(f"cannot read {what} {path}: {exc.strerror or exc}") from None
    if not text.strip():
        raise DataError(f"{what} {path} is empty ({len(text)} bytes)")
    try:
        return loads(text)
    except (ValueError, UnicodeDecodeError) as exc:
        raise DataError(f"{what} {path} is not valid JSON ({exc})") from None


def _remove(path: Path) -> None:
    try:
        if path.is_dir():
            shutil.rmtree(path, ignore_errors=True)
        else:
            path.unlink(missing_ok=True)
    except OSError:
        pass


def remove_stale_temporaries(folder: Path) -> int:
    """Delete the temporary files and staging folders a killed writer left in ``folder``; returns how many."""
    n = 0
    if not folder.is_dir():
        return 0
    for p in folder.iterdir():
        if p.name.startswith(".") and (p.name.endswith(".tmp") or p.name.startswith(".staging-")):
            _remove(p)
            n += 1
    return n


@contextmanager
def staged_outputs(out_dir: str | os.PathLike[str]) -> Iterator[Path]:
    """A staging folder inside ``out_dir``: write every output of one run into it; on leaving the block they are
    moved into ``out_dir`` (replacing older ones), or, if the block raised, removed with nothing moved."""
    out = Path(out_dir)
    try:
        stage = Path(tempfile.mkdtemp(prefix=".staging-", dir=out))
    except OSError as exc:
        raise OutputError(f"cannot write into {out}: {exc.strerror or exc}") from None
    try:
        yield stage
        for item in sorted(stage.iterdir()):
            os.replace(item, out / item.name)
    except OSError as exc:
        raise OutputError(f"cannot write the outputs into {out}: {describe(exc)}; nothing was written") from None
    finally:
        _remove(stage)


def _check_writable(folder: Path, option: str) -> None:
    try:
        fd, probe = tempfile.mkstemp(prefix=".write-check-", suffix=".tmp", dir=folder)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise OutputError(f"{option} {folder} is not writable: {exc.strerror or exc}") from None


def prepare_out_dir(text: str | os.PathLike[str] | None, option: str = "--out") -> Path:
    """The output folder ``text``, created if needed and checked writable, before anything is simulated."""
    if text is None or not str(text).strip():
        raise OutputError(f"{option} is empty; give the folder to write to, e.g. {option} results/run")
    path = Path(text)
    if path.exists() and not path.is_dir():
        raise OutputError(f"{option} {path} is a file, not a folder; give a folder to write the outputs into")
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"{option} {path}: cannot create the folder: {exc.strerror or exc}") from None
    _check_writable(path, option)
    return path


def prepare_out_file(
    text: str | os.PathLike[str] | None, *, option: str = "--out", suffixes: tuple[str, ...], default_name: str
) -> Path:
    """The output file ``text`` (an existing folder means ``folder/default_name``), its folder created and checked
    writable, its suffix one of ``suffixes``."""
    if text is None or not str(text).strip():
        raise OutputError(f"{option} is empty; give a file to write, e.g. {option} {default_name}")
    path = Path(text)
    if path.is_dir() or str(text).endswith(os.sep):
        path = path / default_name
    if path.suffix.lower() not in suffixes:
        raise OutputError(
            f"{option} {path}: cannot write a {path.suffix or 'suffix-less'} file; "
            f"valid suffixes: {', '.join(suffixes)}"
        )
    if path.exists() and path.is_dir():
        raise OutputError(f"{option} {path} is a folder, not a file")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"{option} {path}: cannot create the folder {path.parent}: {exc.strerror or exc}") from None
    _check_writable(path.parent, option)
    return path


def save_figure(plt: Any, fig: Any, out: str | Path, dpi: int = 130) -> Path:
    """Save ``fig`` to ``out`` (its format from the suffix) atomically, creating the folder, and close it."""
    import io

    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    buffer = io.BytesIO()
    try:
        fig.savefig(buffer, dpi=dpi, format=out.suffix.lstrip(".").lower() or "png")
    finally:
        plt.close(fig)
    return atomic_write(out, buffer.getvalue())
