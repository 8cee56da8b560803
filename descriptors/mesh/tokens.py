"""Tokenising text mesh files: token rows, numeric conversion, polygons, and line tables.

Shared by the OFF, OBJ and ASCII PLY readers. Tokens are parsed with numpy's correctly rounded
string-to-double conversion, so ASCII files are read exactly (as float64); a token that does not
convert raises :class:`~descriptors.mesh.errors.MeshError` naming it.

The OFF, OBJ and ASCII PLY readers each have a fast path: splitting a 100k-vertex file line by
line in Python costs most of a second, so the common layouts (one element per line, the same
number of tokens on every line of a block) are read from byte offsets found by numpy
(:func:`line_table`), each block tokenized in one call and converted by the same numpy casts. A
fast path returns None on anything it does not recognise, and the line-by-line reader then reads
the file (and words the error): both accept the same files and return the same arrays.
"""

from __future__ import annotations

import re
import warnings

import numpy as np

from descriptors.mesh.errors import MeshError

# ``bytes.split()`` separates tokens at these bytes; every other byte below 33 is a token byte to
# it, and a file holding one is left to the line-by-line reader.
_WHITESPACE = b" \t\n\r\x0b\x0c"
_CONTROL = bytes(i for i in range(33) if i not in _WHITESPACE)
_DIGITS_AND_SPACE = b"0123456789" + _WHITESPACE
_DECIMAL_AND_SPACE = _DIGITS_AND_SPACE + b".eE+-"

COMMENT = re.compile(rb"#[^\r\n]*")

# More line breaks than this per announced element ("\r\n" counts two) and a file is not one
# element per line: its line table would cost more memory than the file.
MAX_BREAKS_PER_ELEMENT = 2

# Blocks split into more runs than this (OBJ groups interleaved with other records) are read
# line by line.
_MAX_RUNS = 64


def _parse(tokens, dtype, conv, kind: str, what: str, name: str) -> np.ndarray:
    """``tokens`` (nested lists of bytes) cast to ``dtype``; on failure the first bad one named."""
    try:
        return np.array(tokens, dtype=np.bytes_).astype(dtype)
    except (ValueError, OverflowError, TypeError):
        bad = _first_bad(tokens, conv)
        raise MeshError(f"{name}: {what}: {kind}: {bad}") from None


def floats(tokens, what: str, name: str) -> np.ndarray:
    """Tokens as float64 (correctly rounded); raises MeshError naming ``what`` and the token."""
    return _parse(tokens, np.float64, float, "not a number", what, name)


def ints(tokens, what: str, name: str) -> np.ndarray:
    """Tokens as int64; raises MeshError naming ``what`` and the first token that is no index."""
    return _parse(tokens, np.int64, int, "not an integer index", what, name)


def _first_bad(tokens, conv) -> str:
    """The first token ``conv`` refuses (an int beyond ±2**62 counts as refused), for messages."""
    flat = np.asarray(tokens, dtype=np.bytes_).ravel()
    for t in flat:
        try:
            v = conv(t)
            if conv is int and not -(2**62) < v < 2**62:
                raise ValueError
        except ValueError:
            return repr(bytes(t[:24]))[1:]
    return "?"


def header_count(token: bytes, what: str, name: str) -> int:
    """A header's element count: a non-negative integer, or MeshError."""
    try:
        n = int(token)
    except ValueError:
        raise MeshError(f"{name}: malformed header: {what} count {repr(token[:24])[1:]}") from None
    if n < 0:
        raise MeshError(f"{name}: negative {what} count {n} in header")
    return n


def require_text(data: bytes, name: str, kind: str) -> None:
    """Refuse a file of a text format (``kind``) whose first 64 KiB hold a NUL byte."""
    if b"\0" in data[:65536]:
        raise MeshError(f"{name}: not a text {kind} file (binary data)")


def triangulate(counts: np.ndarray, flat: np.ndarray, name: str) -> np.ndarray:
    """Fan-triangulate polygons given as ``counts`` and their concatenated vertex lists."""
    if counts.size and counts.min() < 3:
        f = int(np.argmax(counts < 3))
        raise MeshError(f"{name}: face {f} has {int(counts[f])} vertices (at least 3 needed)")
    start = np.concatenate([[0], np.cumsum(counts)[:-1]])
    ntri = counts - 2
    poly = np.repeat(np.arange(len(counts)), ntri)
    j = np.arange(int(ntri.sum())) - np.repeat(np.cumsum(ntri) - ntri, ntri)
    s = start[poly]
    return np.column_stack([flat[s], flat[s + j + 1], flat[s + j + 2]])


def token_lines(data: bytes, comment: bytes | None = b"#") -> list[list[bytes]]:
    """Non-empty lines split into tokens, with comments (from ``comment`` on) removed."""
    out = []
    for ln in data.splitlines():
        if comment is not None and comment in ln:
            ln = ln.split(comment, 1)[0]
        t = ln.split()
        if t:
            out.append(t)
    return out


def faces_from_rows(rows: list[list[bytes]], name: str, counted: bool) -> np.ndarray:
    """Faces from token rows: ``n i0 .. in-1 [extra]`` (counted, OFF/PLY) or ``i0 .. in-1``."""
    if counted:
        if rows and all(len(r) >= 4 and r[0] == b"3" for r in rows):
            return ints([r[1:4] for r in rows], "faces", name).reshape(-1, 3)
        counts = ints([r[0] for r in rows], "face vertex counts", name)
        if counts.size and counts.min() < 0:
            raise MeshError(f"{name}: negative face vertex count {int(counts.min())}")
        short = [i for i, r in enumerate(rows) if len(r) < 1 + int(counts[i])]
        if short:
            raise MeshError(f"{name}: face {short[0]} lists fewer indices than its count")
        items = [t for r, c in zip(rows, counts, strict=True) for t in r[1 : 1 + int(c)]]
        flat = ints(items, "faces", name)
    else:
        counts = np.array([len(r) for r in rows], dtype=np.int64)
        flat = ints([t for r in rows for t in r], "faces", name)
    return triangulate(counts, flat, name)


def line_table(data: bytes) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """Byte ranges ``[begin, end)`` and token counts of the non-empty lines of ``data``.

    Lines and tokens are those of ``data.splitlines()`` and ``line.split()``. None when
    ``data`` holds a control byte, which ``split`` would take as part of a token.
    """
    if len(data.translate(None, _CONTROL)) != len(data):
        return None
    a = np.frombuffer(data, dtype=np.uint8)
    space = a <= 32
    starts = np.flatnonzero(space[:-1] > space[1:]) + 1
    if len(a) and not space[0]:
        starts = np.concatenate([[0], starts])
    breaks = np.flatnonzero((a == 10) | (a == 13) if b"\r" in data else a == 10)
    begin = np.concatenate([[0], breaks + 1])
    end = np.concatenate([breaks, [len(a)]])
    ntok = np.diff(np.searchsorted(starts, end), prepend=0)
    keep = ntok > 0
    return begin[keep], end[keep], ntok[keep]


def line_breaks(data: bytes) -> int:
    """Line breaks in ``data`` ("\r\n" counts two)."""
    return data.count(b"\n") + (data.count(b"\r") if b"\r" in data else 0)


def line_runs(begin: np.ndarray, end: np.ndarray) -> list[tuple[int, int]] | None:
    """Byte ranges covering runs of lines with nothing but line breaks between them."""
    # two bytes apart at most: "\n", "\r\n" or "\n\n" (an empty line holds no token)
    gap = np.flatnonzero(begin[1:] > end[:-1] + 2) + 1
    if len(gap) >= _MAX_RUNS:
        return None
    first = np.concatenate([[0], gap]).tolist()
    last = (np.append(gap, len(begin)) - 1).tolist()
    return [(int(begin[i]), int(end[j])) for i, j in zip(first, last, strict=True)]


def uniform_tokens(ntok: np.ndarray, at_least: int) -> int | None:
    """The token count shared by every line, when there is one and it is at least ``at_least``."""
    if len(ntok) == 0 or ntok.min() != ntok.max() or ntok[0] < at_least:
        return None
    return int(ntok[0])


def float_columns(tokens: list[bytes], n: int, k: int, cols: list[int]) -> np.ndarray | None:
    """Columns ``cols`` of ``n`` rows of ``k`` tokens, converted as :func:`floats` does."""
    if len(tokens) != n * k:
        return None
    # numpy casts bytes to float64 through Python's float(): the same numbers, the same refusals
    picked = tokens if cols == list(range(k)) else [t for c in cols for t in tokens[c::k]]
    try:
        flat = np.fromiter(map(float, picked), dtype=np.float64, count=len(picked))
    except (ValueError, OverflowError, TypeError):
        return None
    return flat.reshape(n, k) if picked is tokens else flat.reshape(len(cols), n).T


def decimal_columns(block: bytes, n: int, k: int, cols: list[int]) -> np.ndarray | None:
    """Columns ``cols`` of a block of ``n`` rows of ``k`` plain decimal numbers, or None.

    numpy's C parser reads the block at once, several times faster than one Python ``float``
    per token; both round correctly, so the numbers are the same. Only digits, signs, points,
    exponents and whitespace are accepted (no ``nan``, ``inf``, hexadecimal or underscores,
    which :func:`float_columns` judges as ``float`` does), and every token must give exactly
    one number: a malformed one stops the parser (an error here) or splits in two (a count
    that no longer matches, since a token giving none is an error).
    """
    if block.translate(None, _DECIMAL_AND_SPACE):
        return None
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        try:
            vals = np.fromstring(block, dtype=np.float64, sep=" ")
        except (ValueError, DeprecationWarning):
            return None
    if vals.size != n * k:
        return None
    vals = vals.reshape(n, k)
    return vals if cols == list(range(k)) else np.ascontiguousarray(vals[:, cols])


def digit_ints(block: bytes, count: int) -> np.ndarray | None:
    """The ``count`` integers of a block of digits and whitespace, or None."""
    if block.translate(None, _DIGITS_AND_SPACE):
        return None
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        try:
            vals = np.fromstring(block, dtype=np.int64, sep=" ")
        except (ValueError, DeprecationWarning):
            return None
    # fromstring saturates on overflow, where ints refuses the token
    if vals.size != count or (vals.size and vals.max() >= 2**62):
        return None
    return vals


def counted_faces(data: bytes, begin, end, ntok, name: str) -> np.ndarray | None:
    """Faces from OFF/PLY lines ``c i0 .. ic-1`` that all have the same ``c``, or None."""
    t = uniform_tokens(ntok, 4)
    if t is None:
        return None
    n = len(ntok)
    vals = digit_ints(data[int(begin[0]) : int(end[-1])], n * t)
    if vals is None:
        return None
    vals = vals.reshape(n, t)
    if not (vals[:, 0] == t - 1).all():
        return None
    if t == 4:
        return vals[:, 1:]
    return triangulate(np.full(n, t - 1, dtype=np.int64), vals[:, 1:].ravel(), name)
