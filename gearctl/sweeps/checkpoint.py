"""The checkpoint of a sweep: one JSON line per finished value, so an interrupted run resumes.

The file (``sweep.jsonl`` of the command line) starts with a header line
``{"sweep": fingerprint}`` -- the model's content (a hash of its equations, output, period,
switching functions, jumps, parameter table and backlash mode), the swept parameter and
values, the full parameter set, the initial states, every option, the perturbation table and
seed, the gearctl version and the format -- and then holds one line per finished value: the
chain and the value's index, and the point as
:meth:`SweepPoint.to_dict <gearctl.sweeps.SweepPoint.to_dict>` writes it. Each line is
appended and flushed to disk as soon as its round is done.

Opening with ``resume=True`` checks the header against the sweep's (a mismatch is refused,
naming what differs), drops the last line when an interruption cut it and rewrites the file
atomically (temporary file, then rename) before appending again, so a resumed run ends with
exactly the lines of an uninterrupted one. Any other line that is not a record is refused,
naming the file and the line. Without ``resume`` a file that already holds finished records
is refused, never replaced: it is only overwritten when it holds none. While a sweep writes
the file it holds an exclusive lock (``fcntl.flock`` on ``<file>.lock``), so a second sweep
into the same checkpoint is refused at once instead of interleaving its records.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

from gearctl.errors import InputError
from gearctl.io import dumps
from gearctl.sweeps.points import SweepPoint

try:
    import fcntl
except ImportError:  # pragma: no cover - not POSIX: no lock
    fcntl = None

FORMAT = 2
"""Version of the line format (1: gearctl 0.1's records); a checkpoint of another is refused."""

Key = tuple[str, int, int]
"""A finished value's key: ``(chain, start, index)``."""

_RECORD = ("chain", "start", "index", "value", "states", "poincare", "rms", "period", "message")


def _read(
    path: Path, tag: str = "sweep", fields: tuple[str, ...] = _RECORD
) -> tuple[dict | None, list[tuple[int, str, dict]]]:
    """The header (under ``tag``) and the record lines ``(line number, text, record)`` of a checkpoint
    file, each record holding ``fields``.

    The last line is dropped when it is not valid JSON (cut by an interruption); any other line
    that is not a record is refused."""
    lines = path.read_text(encoding="utf-8", errors="replace").splitlines()
    while lines and not lines[-1].strip():
        lines.pop()
    parsed = []
    for n, line in enumerate(lines, 1):
        try:
            parsed.append((n, line, json.loads(line)))
        except ValueError:
            if n == len(lines):
                break  # a line cut by the interruption
            raise InputError(
                f"checkpoint: {path} line {n} is not JSON (the file is damaged); "
                "pass another checkpoint="
            ) from None
    if not parsed:
        return None, []
    head = parsed[0][2].get(tag) if isinstance(parsed[0][2], dict) else None
    if not isinstance(head, dict):
        raise InputError(
            f"checkpoint: {path} line 1 is not a {tag} checkpoint header; pass another checkpoint="
        )
    records = parsed[1:]
    for n, _, r in records:
        if not (isinstance(r, dict) and all(k in r for k in fields)):
            raise InputError(
                f"checkpoint: {path} line {n} is not a {tag} record; pass another checkpoint="
            )
    return head, records


def _differences(old: dict, new: dict) -> list[str]:
    """The names of the fingerprint entries that differ (``options.seed``, ``model content`` ...)."""
    names = {"model_hash": "model content", "version": "gearctl version", "format": "file format"}
    out = []
    for k in [*new, *(k for k in old if k not in new)]:
        a, b = old.get(k), new.get(k)
        if a == b:
            continue
        if isinstance(a, dict) and isinstance(b, dict):
            out += [f"{k}.{n}" for n in _differences(a, b)]
        else:
            out.append(names.get(k, k))
    return out


class Checkpoint:
    """A sweep's JSON-lines checkpoint file, opened for appending and locked against a second writer.

    Other runs that checkpoint finished work (basins of attraction) subclass it and set
    :attr:`TAG` and :attr:`FIELDS` and override :meth:`decode` and :meth:`encode`.

    Parameters
    ----------
    path : str or Path
        The file.
    fingerprint : dict
        What defines the sweep's numbers (written in the header, compared on resume).
    resume : bool
        Keep the finished values of a matching file. Otherwise the file starts anew, but only
        when it holds no finished record (one that does is refused, never replaced).

    Attributes
    ----------
    path : Path
        The file.
    points : dict
        The finished points read back, by ``(chain, start, index)``.

    Raises
    ------
    InputError
        With ``resume``, when the file holds a different sweep (the message names what
        differs); without it, when the file holds finished records; when another sweep
        holds the file's lock; when a line is not a record.
    """

    TAG = "sweep"
    """The header's key and the name of the run in messages."""
    FIELDS = _RECORD
    """The keys every record line holds."""

    def __init__(self, path, fingerprint: dict, resume: bool = False):
        self.path = Path(path)
        self._lock = None
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._acquire()
        try:
            self._open(fingerprint, resume)
        except BaseException:
            self.close()
            raise

    def _acquire(self) -> None:
        """Take the exclusive lock of ``<file>.lock`` (non-blocking)."""
        if fcntl is None:  # pragma: no cover
            return
        fh = open(self.path.with_name(self.path.name + ".lock"), "a+")
        try:
            fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            fh.close()
            raise InputError(
                f"checkpoint: another {self.TAG} is writing {self.path} in {self.path.parent} "
                "(its lock is held); wait for it or pass another checkpoint="
            ) from None
        self._lock = fh

    def _open(self, fingerprint: dict, resume: bool) -> None:
        new = {**fingerprint, "format": FORMAT}
        head = dumps({self.TAG: new})
        new = json.loads(head)[self.TAG]
        self.points: dict = {}
        lines = [head]
        if self.path.exists():
            old, records = _read(self.path, self.TAG, self.FIELDS)
            if not resume and records:
                raise InputError(
                    f"checkpoint: {self.path} holds {len(records)} finished records "
                    "(refused, not replaced): pass resume=True to continue it or another checkpoint="
                )
            if resume and old is not None and old != new:
                what = ", ".join(_differences(old, new)) or "header"
                raise InputError(
                    f"resume: {self.path} holds a different {self.TAG} ({what} differ); "
                    "pass another checkpoint= or resume=False"
                )
            if resume and old is not None:
                for n, _, r in records:
                    try:
                        key, point = self.decode(r)
                    except (KeyError, TypeError, ValueError, IndexError):
                        raise InputError(
                            f"checkpoint: {self.path} line {n} is not a {self.TAG} record; "
                            "pass another checkpoint="
                        ) from None
                    self.points[key] = point
                lines = [head] + [line for _, line, _ in records]
        tmp = self.path.with_name(self.path.name + ".part")
        tmp.write_text("\n".join(lines) + "\n", encoding="utf-8")
        os.replace(tmp, self.path)

    def decode(self, record: dict) -> tuple:
        """The key and the finished work of one record line (:meth:`encode` reversed).

        Parameters
        ----------
        record : dict
            The parsed line.

        Returns
        -------
        tuple
            ``((chain, start, index), SweepPoint)``.
        """
        point = SweepPoint.from_dict(record)
        return (str(record["chain"]), int(record["start"]), int(record["index"])), point

    def encode(self, key: tuple, value) -> dict:
        """The record line of one finished piece of work.

        Parameters
        ----------
        key : tuple
            ``(chain, start, index)``.
        value : SweepPoint
            The point.

        Returns
        -------
        dict
            What is written (JSON values).
        """
        c, _, i = key
        return {"chain": c, "index": i, **value.to_dict()}

    def append(self, finished: dict) -> None:
        """Append finished work and flush it to disk.

        Parameters
        ----------
        finished : dict
            Finished work by key (points by ``(chain, start, index)``).
        """
        text = "".join(dumps(self.encode(k, q)) + "\n" for k, q in finished.items())
        with open(self.path, "a", encoding="utf-8") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())

    def close(self) -> None:
        """Release the lock (the file stays)."""
        if self._lock is not None:
            self._lock.close()
            self._lock = None

    def __enter__(self) -> Checkpoint:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
