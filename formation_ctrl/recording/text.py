"""Text from a recording made elsewhere, made safe to print."""

from __future__ import annotations


def escaped(text: str) -> str:
    """``text`` safe to print on a terminal: every character that is not printable (ESC,
    BEL, newline, NUL …, which a recording made elsewhere may hold) as its Python escape,
    ``\\x1b``."""
    if text.isprintable():
        return text
    return "".join(ch if ch.isprintable() else repr(ch)[1:-1] for ch in text)
