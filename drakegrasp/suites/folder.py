"""A suite's output folder: owned, locked, written beside and replaced, never followed through a link.

The folder (``--out DIR``) holds what a suite writes: ``results.jsonl`` (the rows),
``timings.jsonl``, ``report.json``, ``report.html`` and ``media/RUN_ID/`` folders, and two files
of its own: the manifest ``.drakegrasp-suite.json`` (the suite that owns the folder, by its name
and the real path of its file, and every file and media folder it wrote) and the lock
``.drakegrasp-suite.lock``, held (``flock``) while a suite works in the folder.

- A fresh run into a folder whose outputs another suite wrote, or no suite (the user's own files
  of these names), is refused unless ``overwrite``; resuming or repeating a run there is refused.
  A second suite while one works in the folder is refused (the lock).
- Nothing is removed or replaced before the new run has its first row: the rows are written
  beside (a new file), then put in the place of the old ones (``os.replace``) with that row.
- Only what the manifest lists is ever removed: a media folder's own files, then the folder when
  nothing else is left in it.
- No path is followed through a symbolic link to remove, append or embed: outputs that are links
  are refused, files are opened with ``O_NOFOLLOW``, reports replaced (a link is replaced, never
  its target).
- Resume repairs a torn last line (a row cut short by a crash, without its newline) by cutting
  it off, so that no row is ever appended onto it; each run counts once, its last complete row
  winning, and the rows are compacted to one per run when the run is done.
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import json
import os
import re
import stat
import tempfile
from pathlib import Path
from typing import Iterable, Optional

from drakegrasp.errors import InvalidParameterError, quoted_path

RESULTS = "results.jsonl"
TIMINGS = "timings.jsonl"
REPORT_JSON = "report.json"
REPORT_HTML = "report.html"
#: Folder of the worst runs' media, one folder per run with its own ``media.json``.
MEDIA = "media"
MEDIA_MANIFEST = "media.json"
#: The folder's manifest and lock (hidden files of the suite's own).
MANIFEST = ".drakegrasp-suite.json"
LOCK = ".drakegrasp-suite.lock"
#: The files a suite writes into its folder (a folder holding one of them holds results).
OUTPUTS = (RESULTS, TIMINGS, REPORT_JSON, REPORT_HTML)
#: Version of the manifest's layout.
MANIFEST_FORMAT = 1
#: What a run id looks like (``CCC-IIII``): the only names of media folders ever made or removed.
RUN_ID = re.compile(r"^\d{3}-\d{4,}$")
#: Flags of every file the suite opens: never through a link, never inherited by a child.
_NOFOLLOW = os.O_NOFOLLOW | os.O_CLOEXEC


def check_out(out) -> Path:
    """``--out``: a folder that exists or can be made, and takes a new file; one error naming it
    otherwise (nothing is made: a probe folder is made and removed)."""
    out = os.fspath(out) if isinstance(out, os.PathLike) else out
    if not isinstance(out, str) or not out.strip() or "\0" in out:
        raise InvalidParameterError(f"--out {quoted_path(out)} names no folder")
    path = Path(out)
    existing = os.path.abspath(out)
    while not os.path.lexists(existing):
        existing = os.path.dirname(existing)
    if not os.path.isdir(existing):
        what = "is" if existing == os.path.abspath(out) else f"lies under {existing!r}, which is"
        raise InvalidParameterError(f"--out {quoted_path(out)} {what} a file, not a folder")
    try:
        os.rmdir(tempfile.mkdtemp(dir=existing, prefix=".drakegrasp-probe-"))
    except OSError as error:
        raise InvalidParameterError(f"--out {quoted_path(out)}: cannot write in {existing!r}: "
                                    f"{error.strerror or error}") from None
    return path


def identity(spec) -> dict:
    """What names a suite as a folder's owner: its name and the real path of its file."""
    return {"name": spec.name, "file": os.path.realpath(spec.path)}


def read_regular(path: Path) -> bytes:
    """The bytes of a regular file, never through a link (OSError otherwise)."""
    fd = os.open(path, os.O_RDONLY | _NOFOLLOW | os.O_NONBLOCK)
    try:
        if not stat.S_ISREG(os.fstat(fd).st_mode):
            raise OSError(errno.EINVAL, f"{path} is not a regular file")
        chunks = []
        while chunk := os.read(fd, 1 << 20):
            chunks.append(chunk)
        return b"".join(chunks)
    finally:
        os.close(fd)


def parse_rows(data: bytes) -> tuple[dict, int]:
    """(run id -> its last complete row, in the order the ids first came; lines that were no row
    or repeated an id)."""
    rows, extra = {}, 0
    for line in data.split(b"\n"):
        if not line.strip():
            continue
        try:
            row = json.loads(line)
        except (json.JSONDecodeError, UnicodeDecodeError):
            extra += 1
            continue
        if not isinstance(row, dict) or not isinstance(row.get("id"), str):
            extra += 1
            continue
        extra += row["id"] in rows
        rows[row["id"]] = row
    return rows, extra


def read_rows(out_dir) -> list[dict]:
    """Each run's last complete row in ``out_dir/results.jsonl`` (never through a link)."""
    try:
        return list(parse_rows(read_regular(Path(out_dir) / RESULTS))[0].values())
    except FileNotFoundError:
        return []


@contextlib.contextmanager
def claimed(spec, where):
    """``where`` as a claimed :class:`SuiteFolder` of ``spec``: itself when it is one, else the
    folder at that path, claimed (locked, this suite's) for as long as the block runs."""
    if isinstance(where, SuiteFolder):
        yield where
        return
    folder = SuiteFolder(str(where), identity(spec))
    folder.claim("resume", overwrite=False)
    try:
        yield folder
    finally:
        folder.release()


def _line(record: dict) -> bytes:
    return (json.dumps(record, sort_keys=True) + "\n").encode()


class SuiteFolder:
    """The output folder of one suite (module docstring): checked, claimed, written, released."""

    def __init__(self, out, owner: dict):
        self.path = check_out(out)
        self.owner = owner
        self.manifest = self._read_manifest()
        self._lock: Optional[int] = None

    # --- the manifest -------------------------------------------------------------------------

    def _read_manifest(self) -> Optional[dict]:
        try:
            data = json.loads(read_regular(self.path / MANIFEST))
        except (OSError, ValueError):
            return None
        if not isinstance(data, dict) or data.get("format") != MANIFEST_FORMAT:
            return None
        files = data.get("files") if isinstance(data.get("files"), list) else []
        media = data.get("media") if isinstance(data.get("media"), dict) else {}
        return {"format": MANIFEST_FORMAT, "suite": data.get("suite"), "files": [f for f in files if f in OUTPUTS],
                "media": {k: [f for f in v if isinstance(f, str) and "/" not in f]
                          for k, v in media.items() if isinstance(v, list) and RUN_ID.match(str(k))}}

    def ours(self, name: str) -> bool:
        """Whether this suite wrote the output ``name`` (its manifest names the suite and the file)."""
        return self.manifest is not None and self.manifest["suite"] == self.owner and name in self.manifest["files"]

    def _save_manifest(self) -> None:
        self.replace(MANIFEST, json.dumps(self.manifest, indent=1, sort_keys=True), record=False)

    def _record(self, name: str) -> None:
        if self.manifest is None or self.manifest["suite"] != self.owner:
            self.manifest = {"format": MANIFEST_FORMAT, "suite": self.owner, "files": [],
                             "media": (self.manifest or {}).get("media", {})}
        if name not in self.manifest["files"]:
            self.manifest["files"].append(name)
        self._save_manifest()

    # --- checks, before anything is written ------------------------------------------------------

    def foreign(self) -> list[str]:
        """The outputs in the folder that this suite did not write."""
        return [name for name in OUTPUTS if os.path.lexists(self.path / name) and not self.ours(name)]

    def check(self, mode: str, overwrite: bool, inputs: Iterable[str] = ()) -> bool:
        """Refuse what the run may not do here (module docstring); whether it starts afresh.

        ``mode``: ``fresh`` (replace the rows), ``resume`` (skip the runs done) or ``only`` (repeat
        some runs, keep the others); ``inputs``: the suite file and its input files, which no output
        may be."""
        where = str(self.path)
        for name in OUTPUTS + (MANIFEST, LOCK, MEDIA):
            path = self.path / name
            try:
                info = os.lstat(path)
            except FileNotFoundError:
                continue
            except OSError as error:
                raise InvalidParameterError(f"--out {where!r}: cannot look at {name}: {error.strerror}") from None
            if stat.S_ISLNK(info.st_mode):
                raise InvalidParameterError(f"--out {where!r}: {name} is a symbolic link; a suite never writes "
                                            "through one: remove it or choose another --out")
            if name == MEDIA and not stat.S_ISDIR(info.st_mode):
                raise InvalidParameterError(f"--out {where!r}: {name} is not a folder; move it or choose another --out")
            if name != MEDIA and not stat.S_ISREG(info.st_mode):
                raise InvalidParameterError(f"--out {where!r}: {name} is not a regular file; move it or choose "
                                            "another --out")
        own = {os.path.realpath(self.path / name) for name in OUTPUTS + (MANIFEST, LOCK)}
        media = os.path.realpath(self.path / MEDIA)
        for given in inputs:
            real = os.path.realpath(given)
            if real in own or Path(real).is_relative_to(media):
                name = os.path.relpath(real, os.path.realpath(self.path))
                raise InvalidParameterError(f"{given!r} is the suite's own {name} in --out {where!r}, which it "
                                            "writes (or removes): choose another --out")
        foreign = self.foreign()
        if not foreign:
            return mode == "fresh"
        other = self.manifest["suite"] if self.manifest is not None else None
        whose = (f"suite {other.get('name')!r} ({other.get('file')}) wrote them" if isinstance(other, dict)
                 and other != self.owner else "no suite's manifest names them")
        names = ", ".join(foreign)
        if mode == "resume":
            raise InvalidParameterError(f"--out {where!r} holds {names} that this suite did not write ({whose}): "
                                        "nothing to resume; run afresh into another --out, or with --overwrite")
        if not overwrite:
            raise InvalidParameterError(f"--out {where!r} holds {names} that this suite did not write ({whose}); "
                                        "give --overwrite to replace them, or choose another --out")
        return True

    def claim(self, mode: str, overwrite: bool, inputs: Iterable[str] = ()) -> bool:
        """Make the folder, take its lock and check again under it; whether the run starts afresh."""
        try:
            os.makedirs(self.path, exist_ok=True)
            fd = os.open(self.path / LOCK, os.O_RDWR | os.O_CREAT | _NOFOLLOW, 0o644)
        except OSError as error:
            raise InvalidParameterError(f"--out {str(self.path)!r}: cannot make the folder or its lock: "
                                        f"{error.strerror or error}") from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            holder = os.read(fd, 32).decode(errors="replace").strip()
            os.close(fd)
            by = f" (process {holder})" if holder.isdigit() else ""
            raise InvalidParameterError(f"--out {str(self.path)!r}: another suite{by} is working in this folder; "
                                        "wait for it to end, or choose another --out") from None
        os.ftruncate(fd, 0)
        os.write(fd, str(os.getpid()).encode())
        self._lock = fd
        try:
            self.manifest = self._read_manifest()
            return self.check(mode, overwrite, inputs)
        except BaseException:
            self.release()
            raise

    def release(self) -> None:
        if self._lock is not None:
            os.close(self._lock)  # the lock goes with the descriptor; the file stays (others may hold it open)
            self._lock = None

    # --- rows ---------------------------------------------------------------------------------

    def _read(self, name: str) -> bytes:
        try:
            return read_regular(self.path / name) if self.ours(name) else b""
        except FileNotFoundError:
            return b""

    def rows(self) -> list[dict]:
        """Each run's last complete row, in the order the runs first came."""
        return list(parse_rows(self._read(RESULTS))[0].values())

    def timings(self) -> dict:
        """Each run's last timing record, by run id."""
        return parse_rows(self._read(TIMINGS))[0]

    def repair(self) -> int:
        """Cut a torn last line off the rows and the timings (bytes cut in all)."""
        cut = 0
        for name in (RESULTS, TIMINGS):
            if not self.ours(name):
                continue
            try:
                fd = os.open(self.path / name, os.O_RDWR | _NOFOLLOW)
            except FileNotFoundError:
                continue
            try:
                size = os.fstat(fd).st_size
                if size and os.pread(fd, 1, size - 1) != b"\n":
                    data = os.pread(fd, size, 0)
                    keep = data.rfind(b"\n") + 1
                    os.ftruncate(fd, keep)
                    cut += size - keep
            finally:
                os.close(fd)
        return cut

    def compact(self) -> None:
        """Rewrite the rows and timings with one line per run (the last), when a run repeated
        one or a line was no row."""
        for name in (RESULTS, TIMINGS):
            rows, extra = parse_rows(self._read(name))
            if extra:
                self.replace(name, b"".join(_line(r) for r in rows.values()), record=False)

    def writer(self, fresh: bool) -> "RowWriter":
        return RowWriter(self, fresh)

    def _started_afresh(self) -> None:
        """The new rows are in place: this suite owns the folder; its old reports go (they spoke
        of the old rows); media folders stay listed (:func:`drakegrasp.suites.report.make_media`
        keeps those made for the same rows and removes the others)."""
        old = self.manifest
        self.manifest = {"format": MANIFEST_FORMAT, "suite": self.owner, "files": [RESULTS, TIMINGS],
                         "media": (old or {}).get("media", {})}
        for name in (REPORT_JSON, REPORT_HTML):
            if old is not None and name in old["files"]:
                self._remove_file(self.path / name)
        self._save_manifest()

    # --- whole files --------------------------------------------------------------------------

    def replace(self, name: str, data, record: bool = True, folder: Optional[Path] = None) -> None:
        """Write ``data`` (bytes or text) to ``name`` in ``folder`` (default: the suite folder)
        through a new file beside it, then put it in place: never half-written, never through a
        link. ``record``: list it in the manifest as the suite's."""
        folder = folder or self.path
        data = data.encode() if isinstance(data, str) else data
        fd, tmp = tempfile.mkstemp(dir=folder, prefix=f".{name}.", suffix=".new")
        try:
            with os.fdopen(fd, "wb") as out:
                out.write(data)
            umask = os.umask(0)
            os.umask(umask)
            os.chmod(tmp, 0o666 & ~umask)  # as a plain open() would have made it
            os.replace(tmp, folder / name)
        except BaseException:
            if os.path.lexists(tmp):
                os.unlink(tmp)
            raise
        if record:
            self._record(name)

    def _remove_file(self, path: Path) -> None:
        """Remove ``path`` if it is a regular file (never a link's target, never a folder)."""
        try:
            if stat.S_ISREG(os.lstat(path).st_mode):
                os.unlink(path)
        except FileNotFoundError:
            pass

    # --- media --------------------------------------------------------------------------------

    def media_ids(self) -> list[str]:
        return sorted((self.manifest or {}).get("media", {}))

    def media_files(self, run_id: str) -> list[str]:
        return list((self.manifest or {}).get("media", {}).get(run_id, []))

    def media_dir(self, run_id: str) -> Optional[Path]:
        """The folder of ``run_id``'s new media, emptied of the suite's old ones; None when the
        folder is not the suite's (the user's own, or a link)."""
        if not RUN_ID.match(run_id):
            return None
        root = self.path / MEDIA
        if not os.path.lexists(root):
            os.mkdir(root)
        if not stat.S_ISDIR(os.lstat(root).st_mode):
            return None
        folder = root / run_id
        if not os.path.lexists(folder):
            os.mkdir(folder)
            self._record_media(run_id, [])
            return folder
        if not stat.S_ISDIR(os.lstat(folder).st_mode) or run_id not in self.media_ids():
            return None
        for name in self.media_files(run_id):
            self._remove_file(folder / name)
        return folder

    def _record_media(self, run_id: str, files: list[str]) -> None:
        if self.manifest is None or self.manifest["suite"] != self.owner:
            self.manifest = {"format": MANIFEST_FORMAT, "suite": self.owner, "files": [],
                             "media": (self.manifest or {}).get("media", {})}
        self.manifest["media"][run_id] = sorted(files)
        self._save_manifest()

    def write_media(self, run_id: str, folder: Path, files: dict) -> None:
        """Write ``files`` (name -> bytes or text) into ``folder`` (from :meth:`media_dir`), each
        listed in the manifest before it is written."""
        self._record_media(run_id, sorted(set(self.media_files(run_id)) | set(files)))
        for name, data in files.items():
            self.replace(name, data, record=False, folder=folder)

    def remove_media(self, run_id: str) -> None:
        """Remove the media the suite made for ``run_id``: its listed files, then its folder if
        nothing else is in it."""
        folder = self.path / MEDIA / run_id
        if run_id not in self.media_ids():
            return
        if os.path.lexists(folder) and stat.S_ISDIR(os.lstat(folder).st_mode):
            for name in self.media_files(run_id):
                self._remove_file(folder / name)
            try:
                os.rmdir(folder)
            except OSError:  # something not ours is left in it: it stays
                pass
        del self.manifest["media"][run_id]
        self._save_manifest()

    def media_free(self, run_id: str) -> bool:
        """Whether media of ``run_id`` may be written: its folder is absent or the suite's."""
        folder = self.path / MEDIA / run_id
        if not RUN_ID.match(run_id) or (os.path.lexists(self.path / MEDIA)
                                        and not stat.S_ISDIR(os.lstat(self.path / MEDIA).st_mode)):
            return False
        return not os.path.lexists(folder) or (stat.S_ISDIR(os.lstat(folder).st_mode) and run_id in self.media_ids())

    def media_manifest(self, run_id: str) -> Optional[dict]:
        """The ``media.json`` of ``run_id``'s media when they are whole (every file it lists is
        there, made by the suite); None otherwise."""
        data = self.read_media(run_id, MEDIA_MANIFEST)
        try:
            manifest = json.loads(data) if data is not None else None
        except ValueError:
            return None
        if not isinstance(manifest, dict) or not isinstance(manifest.get("files"), list):
            return None
        folder = self.path / MEDIA / run_id
        for name in manifest["files"]:
            if name not in self.media_files(run_id) or not os.path.isfile(folder / name) \
                    or os.path.islink(folder / name):
                return None
        return manifest

    def read_media(self, run_id: str, name: str) -> Optional[bytes]:
        """A media file of ``run_id`` that the suite made, never through a link; None if absent."""
        if name not in self.media_files(run_id):
            return None
        try:
            return read_regular(self.path / MEDIA / run_id / name)
        except OSError:
            return None


class RowWriter:
    """Rows and their timings, one line each, as the runs finish. Afresh, the first row goes into
    new files that then replace the old rows; otherwise the rows are appended (never through a
    link, never onto a torn line: :meth:`SuiteFolder.repair` runs first)."""

    def __init__(self, folder: SuiteFolder, fresh: bool):
        self.folder, self.fresh = folder, fresh
        self._fds: Optional[tuple[int, int]] = None
        self.written = 0

    def _open(self) -> None:
        path = self.folder.path
        if self.fresh:
            made = []
            try:
                for name in (RESULTS, TIMINGS):
                    fd, tmp = tempfile.mkstemp(dir=path, prefix=f".{name}.", suffix=".new")
                    made.append((fd, tmp))
            except BaseException:
                for fd, tmp in made:
                    os.close(fd)
                    os.unlink(tmp)
                raise
            self._fds = (made[0][0], made[1][0])
            self._new = [tmp for _, tmp in made]
            return
        self.folder.repair()
        flags = os.O_WRONLY | os.O_APPEND | os.O_CREAT | _NOFOLLOW
        self._fds = (os.open(path / RESULTS, flags, 0o666), os.open(path / TIMINGS, flags, 0o666))
        for name in (RESULTS, TIMINGS):
            if not self.folder.ours(name):
                self.folder._record(name)

    def write(self, row: dict, timing: dict) -> None:
        if self._fds is None:
            self._open()
        os.write(self._fds[0], _line(row))
        os.write(self._fds[1], _line({"id": row["id"], **timing}))
        self.written += 1
        if self.fresh and self.written == 1:
            umask = os.umask(0)
            os.umask(umask)
            for tmp, name in zip(self._new, (RESULTS, TIMINGS)):
                os.chmod(tmp, 0o666 & ~umask)
                os.replace(tmp, self.folder.path / name)
            self._new = []
            self.folder._started_afresh()

    def close(self) -> None:
        if self._fds is not None:
            for fd in self._fds:
                os.close(fd)
            for tmp in getattr(self, "_new", []):  # no row came: the old rows stay as they were
                if os.path.lexists(tmp):
                    os.unlink(tmp)
            self._fds = None
