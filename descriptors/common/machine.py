"""Facts about the machine this process runs on: memory, cores, cache sizes.

Read from Linux's ``/proc`` and ``/sys`` at call time, never cached in module state; each
function returns None (or a safe fallback) where the fact cannot be read, so callers work the
same on other systems.
"""

from __future__ import annotations

import os
from pathlib import Path

_CACHE_ROOT = Path("/sys/devices/system/cpu/cpu0/cache")
_UNITS = {"K": 1 << 10, "M": 1 << 20, "G": 1 << 30}


def available_memory() -> int | None:
    """``MemAvailable`` of ``/proc/meminfo`` in bytes, or None where it cannot be read."""
    try:
        with open("/proc/meminfo", "rb") as fh:
            for line in fh:
                if line.startswith(b"MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    return None


def available_cores() -> int:
    """Cores this process may run on (its CPU affinity), at least 1."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):  # no affinity outside Linux
        return max(1, os.cpu_count() or 1)


def _parse_size(text: str) -> int | None:
    text = text.strip().upper()
    if not text:
        return None
    try:
        if text[-1] in _UNITS:
            return int(text[:-1]) * _UNITS[text[-1]]
        return int(text)
    except ValueError:
        return None


def cache_bytes(level: int, root: Path = _CACHE_ROOT) -> int | None:
    """Size in bytes of the data (or unified) cache of ``level`` seen by CPU 0.

    Parameters
    ----------
    level : int
        Cache level, 1–3.
    root : Path, optional
        The ``cache`` folder of a CPU in sysfs (a parameter so that tests can point it elsewhere).

    Returns
    -------
    int or None
        The size, or None where sysfs does not report that level.
    """
    try:
        entries = sorted(root.glob("index*"))
    except OSError:
        return None
    for entry in entries:
        try:
            if int((entry / "level").read_text()) != level:
                continue
            if (entry / "type").read_text().strip() not in ("Data", "Unified"):
                continue
            return _parse_size((entry / "size").read_text())
        except (OSError, ValueError):
            continue
    return None
