"""Numbers as the command line prints them, for the pages' blocks: four significant digits, a force reduction to
four places."""

from __future__ import annotations


def number(value: float | None) -> str:
    return "" if value is None else f"{value:.4g}"


def reduction(value: float | None, bold: bool = False) -> str:
    return "" if value is None else (f"**{value:.4f}**" if bold else f"{value:.4f}")
