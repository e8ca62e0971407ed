"""A rich progress bar with elapsed and remaining time, shared by long-running stages."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager


@contextmanager
def progress_bar(
    description: str, total: int, enabled: bool = True, unit: str = ""
) -> Iterator[Callable[..., None]]:
    """Show a progress bar on standard error; yields ``advance(n=1)``.

    With ``enabled`` false, nothing to do, or a standard error that is neither a terminal nor a
    Jupyter notebook (a log file, a pipe, CI), ``advance`` does nothing and nothing is drawn.
    """
    if not enabled or total <= 0:
        yield lambda n=1: None
        return
    from rich.console import Console

    console = Console(stderr=True)
    if not (console.is_terminal or console.is_jupyter):
        yield lambda n=1: None
        return
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    columns = [TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn()]
    if unit:
        columns.append(TextColumn(unit))
    columns += [TimeElapsedColumn(), TextColumn("ETA"), TimeRemainingColumn()]
    with Progress(*columns, console=console, transient=False) as bar:
        task = bar.add_task(description, total=total)
        yield lambda n=1: bar.advance(task, n)
