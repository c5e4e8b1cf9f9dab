"""The checkpoint of a basin run: one JSON line per finished block of grid rows.

The file (``basins.jsonl`` of the command line) is a :class:`gearctl.sweeps.checkpoint.Checkpoint`
with the header ``{"basins": fingerprint}`` (model name and content hash, gearctl version,
parameters, grid, shared state, inputs and every option) and one line per finished block:
``block`` (its index), ``labels`` and ``periods_run`` of its cells (indices into the run's
catalogue), and ``entries``, the catalogue entries the block added or changed
(``{"index": i, ...}``, :meth:`~gearctl.global_dynamics.identify.Entry.record`). Blocks are
finished in order, so replaying the lines rebuilds the catalogue each later block started
from, and ``resume=True`` ends with the labels of an uninterrupted run.
"""

from __future__ import annotations

from gearctl.global_dynamics.identify import Entry
from gearctl.sweeps.checkpoint import Checkpoint


class BasinCheckpoint(Checkpoint):
    """A basin run's JSON-lines checkpoint (module notes); ``points`` maps block index to
    ``(labels, periods_run, [(index, Entry), ...])``.

    Parameters
    ----------
    path : str or Path
        The file.
    fingerprint : dict
        What defines the run's numbers.
    resume : bool
        Keep the finished blocks of a matching file.
    """

    TAG = "basins"
    FIELDS = ("block", "labels", "periods_run", "entries")

    def decode(self, record: dict) -> tuple:
        """The block index and its finished work.

        Parameters
        ----------
        record : dict
            The parsed line.

        Returns
        -------
        tuple
            ``(block, (labels, periods_run, [(index, Entry), ...]))``.
        """
        entries = [(int(r["index"]), Entry.from_record(r)) for r in record["entries"]]
        labels = [int(v) for v in record["labels"]]
        ran = [int(v) for v in record["periods_run"]]
        return int(record["block"]), (labels, ran, entries)

    def encode(self, key: int, value: tuple) -> dict:
        """The line of one finished block.

        Parameters
        ----------
        key : int
            The block index.
        value : tuple
            ``(labels, periods_run, [(index, Entry), ...])``.

        Returns
        -------
        dict
            The JSON record.
        """
        labels, ran, entries = value
        return {
            "block": int(key),
            "labels": [int(v) for v in labels],
            "periods_run": [int(v) for v in ran],
            "entries": [{"index": int(i), **e.record()} for i, e in entries],
        }
