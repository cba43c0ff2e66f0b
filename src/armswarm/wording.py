"""Words for people: counts with the right plural ("1 iteration", "3 iterations")."""

from __future__ import annotations


def plural(count: int, noun: str, plural_form: str | None = None) -> str:
    """``"1 iteration"``, ``"2 iterations"``; ``plural_form`` for irregular nouns (default ``noun + "s"``).
    For a phrase ("self-collision pair") the last word takes the plural."""
    n = int(count)
    return f"{n} {noun if n == 1 else (plural_form or noun + 's')}"
