"""Campaign progress: a tqdm bar on a terminal, one plain line per finished run otherwise."""

from __future__ import annotations

import sys
from typing import TextIO

__all__ = ["Progress"]


class Progress:
    """Report finished runs to ``stream`` (stderr by default).

    Parameters
    ----------
    total : int
        Runs in the campaign.
    skipped : int
        Runs already complete on disk (resume); counted as done from the start.
    stream : file, optional
        Where to write; a tqdm bar if it is a terminal, plain lines otherwise.
    """

    def __init__(self, total: int, skipped: int = 0, stream: TextIO | None = None) -> None:
        self.stream = stream if stream is not None else sys.stderr
        self.total = total
        self.done = skipped
        self.failed = 0
        self._bar = None
        if self.stream.isatty():
            from tqdm import tqdm

            self._bar = tqdm(total=total, initial=skipped, unit="run", file=self.stream,
                             dynamic_ncols=True)
        elif skipped:
            self._line(f"resume: {skipped} of {total} runs already complete")

    def _line(self, text: str) -> None:
        self.stream.write(text + "\n")
        self.stream.flush()

    def update(self, record: dict) -> None:
        """One run finished; ``record`` is its JSON record."""
        self.done += 1
        status = record.get("status")
        if status != "completed":
            self.failed += 1
        sim = record.get("sim_time_s")
        wall = record.get("wall_time_s")
        text = (f"run {record['index']:03d} {status}"
                + (f" sim {sim:.0f} s" if sim is not None else "")
                + (f" wall {wall:.1f} s" if wall is not None else "")
                + (f": {record.get('reason')}" if status != "completed" else ""))
        if self._bar is not None:
            self._bar.update(1)
            self._bar.set_postfix(failed=self.failed)
            if status != "completed":
                self._bar.write(text)
        else:
            self._line(f"[{self.done}/{self.total}] {text}")

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
