"""An optional tqdm progress bar for the simulation and campaign loops."""

from __future__ import annotations

from typing import Any, Optional, Protocol


class ProgressBar(Protocol):
    """The part of a tqdm bar the loops use."""

    def update(self, n: int = 1) -> Any: ...
    def close(self) -> None: ...


def progress_bar(
    total: int, name: str, unit: str = "it", leave: bool = False
) -> Optional[ProgressBar]:
    """A tqdm bar (``None`` when tqdm is not installed)."""
    try:
        from tqdm import tqdm  # type: ignore[import-untyped, import-not-found, unused-ignore]
    except ImportError:
        return None
    bar: ProgressBar = tqdm(total=total, desc=name, unit=unit, leave=leave)
    return bar
