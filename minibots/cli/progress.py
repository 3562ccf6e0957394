"""Progress on stderr for the long commands: a rich bar on a terminal, plain lines in
logs, and the callbacks that feed it from training and simulation."""

from __future__ import annotations

import sys
import time

import typer


def simulation_note(bar):
    """A simulate progress callback (steps done, total, robots) feeding a Bar."""
    start = time.perf_counter()

    def update(done, total, robots):
        rate = done * robots / max(time.perf_counter() - start, 1e-9)
        bar(done, total, f"{rate / 1e6:.1f} M robot-substeps/s")
    return update


def training_note(bar):
    """A training progress callback feeding a Bar: episodes per run, training success."""
    def update(p):
        bar(p.episodes_done, p.episodes_total, f"train success {p.train_success_rate:.0%}")
    return update


def _duration(seconds: float) -> str:
    """12 s, 4 min 05 s or 2 h 03 min."""
    s = round(seconds)
    if s < 60:
        return f"{s} s"
    if s < 3600:
        return f"{s // 60} min {s % 60:02d} s"
    return f"{s // 3600} h {s % 3600 // 60:02d} min"


def rich_bar(label: str, console):
    """The terminal's progress bar: the note (speed, training success) is the column that
    gives way on a narrow terminal, never the count or the ETA (a task's ``eta`` field,
    which Bar computes)."""
    from rich.progress import (BarColumn, MofNCompleteColumn, Progress, TextColumn,
                               TimeElapsedColumn)
    from rich.table import Column

    def whole():
        return Column(no_wrap=True)
    return Progress(TextColumn(label, table_column=whole()),
                    BarColumn(bar_width=20, table_column=whole()),
                    MofNCompleteColumn(table_column=whole()),
                    TimeElapsedColumn(table_column=whole()),
                    TextColumn("ETA {task.fields[eta]}", table_column=whole()),
                    TextColumn("{task.fields[note]}",
                               table_column=Column(no_wrap=True, overflow="ellipsis", ratio=1)),
                    expand=True, transient=False, console=console)


class Bar:
    """Progress on stderr; yields update(done, total, note, share) (None when quiet). A
    rich bar on a terminal; elsewhere (logs) a plain line at the first update, at every
    tenth of the total or LINE_EVERY_S seconds, whichever first, and at the end. ``share``,
    the fraction of the work done, is for items of different cost (a sweep's runs): the ETA
    then follows it instead of the count."""

    LINE_EVERY_S = 30.0

    def __init__(self, label: str, quiet: bool, unit: str = ""):
        self.label, self.quiet, self.unit = label, quiet, unit
        self.first = self.printed = self.latest = None   # (time, done[, total, note])

    def __enter__(self):
        if self.quiet:
            return None
        self.entered = time.monotonic()
        self.plain = not sys.stderr.isatty()
        if self.plain:
            return self._update
        from rich.console import Console

        self.bar = rich_bar(self.label, Console(stderr=True))
        self.bar.start()
        self.task = self.bar.add_task(self.label, total=None, note="", eta="-")
        return self._update

    def _update(self, done, total, note="", share=None):
        now = time.monotonic()
        if share is None:
            share = done / total if total else 0.0
        self.first = self.first or (now, done, share)
        self.latest = (now, done, total, note, share)
        if not self.plain:
            speed = self._speed(self._rate(now, done))
            eta = self._eta(now, share)
            self.bar.update(self.task, completed=done, total=total,
                            note="  ".join(filter(None, [speed, note])),
                            eta="-" if eta is None else _duration(eta))
        elif total and (self.printed is None or now - self.printed[0] >= self.LINE_EVERY_S
                        or 10 * done // total > 10 * self.printed[1] // total):
            self._line()

    def _rate(self, now: float, done: int) -> float | None:
        """Items per second since the first update (None until there is one to tell)."""
        t0, d0, _ = self.first
        return (done - d0) / (now - t0) if now > t0 and done > d0 else None

    def _eta(self, now: float, share: float) -> float | None:
        """Seconds left at the pace of the work done since the first update (None until
        some is done)."""
        t0, _, s0 = self.first
        return (now - t0) * (1.0 - share) / (share - s0) if now > t0 and share > s0 else None

    def _speed(self, rate: float | None) -> str:
        """'81,000 episodes/s' ('' without a rate or a unit)."""
        if rate is None or not self.unit:
            return ""
        return f"{rate:,.0f} {self.unit}/s" if rate >= 10 else f"{rate:.2g} {self.unit}/s"

    def _line(self) -> None:
        """label: done/total unit (percent), speed, ETA (or the time taken), note."""
        now, done, total, note, share = self.latest
        self.printed = (now, done)
        eta = self._eta(now, share)
        unit = f" {self.unit}" if self.unit else ""
        parts = [f"{self.label}: {done:,}/{total:,}{unit} ({100 * done // total} %)",
                 self._speed(self._rate(now, done))]
        if done >= total:
            parts.append(f"in {_duration(now - self.entered)}")
        elif eta is not None:
            parts.append(f"ETA {_duration(eta)}")
        typer.echo(", ".join(filter(None, parts + [note])), err=True)

    def __exit__(self, kind, *exc):
        if self.quiet:
            return False
        if not self.plain:
            self.bar.stop()
        elif kind is None and self.latest and self.latest[2] and (
                self.printed is None or self.printed[1] != self.latest[1]):
            self._line()
        return False
