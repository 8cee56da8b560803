"""The reader fuzzer's worker: ``python -m experiments.fuzz_worker reader|igl|solid``.

Reads the file names on stdin, one a line, and answers each with one JSON line
``{"status": ...}``: ``read``, ``refused`` (a one-line MeshError, or libigl's own refusal) or
``bug: ...``. :mod:`experiments.fuzz_reader` starts it and restarts it after a crash or a hang;
its address space is limited to :data:`MEMORY_LIMIT` so that a memory blow-up is a finding, not
a stalled machine.
"""

from __future__ import annotations

import json
import logging
import os
import resource
import sys

from descriptors.mesh.errors import MeshError
from descriptors.mesh.readers import read_mesh
from descriptors.mesh.solid_readers import read_solid
from descriptors.mesh.solid_validate import validate_solid
from descriptors.mesh.validate import validate_mesh

MEMORY_LIMIT = 2 << 30  # RLIMIT_AS, bytes


def serve(target: str) -> None:
    """Answer the file names on stdin until it closes (``target``: ``reader``, ``igl`` or
    ``solid``, the tetrahedral readers)."""
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY_LIMIT, MEMORY_LIMIT))
    logging.disable(logging.CRITICAL)
    if target == "igl":
        import igl
        import numpy as np
    # the protocol gets its own copy of stdout; libigl prints to fd 1 (even echoing binary
    # input), so fd 1 is pointed at stderr (discarded by the parent)
    out = os.fdopen(os.dup(1), "w")
    os.dup2(2, 1)
    for line in sys.stdin:
        path = line.rstrip("\n")
        try:
            if target == "igl":
                # libigl's reader, then the first call that trusts its output
                V, F = igl.read_triangle_mesh(path)
                if F.size and F.shape[1] == 3 and len(V):
                    igl.cotmatrix(np.asarray(V, float), np.asarray(F, np.int64))
                status = "read"
            elif target == "solid":
                validate_solid(*read_solid(path))
                status = "read"
            else:
                V, F = read_mesh(path)
                validate_mesh(V, F)
                status = "read"
        except RuntimeError as exc:  # libigl's own refusal ("Failed to read mesh from")
            status = "refused" if target == "igl" else f"bug: RuntimeError: {str(exc)[:200]}"
        except MeshError as exc:
            status = "refused"
            msg = str(exc)
            if "\n" in msg or not msg:
                status = f"bug: MeshError message not one line: {msg!r}"
        except Exception as exc:  # everything else is a finding
            status = f"bug: {type(exc).__name__}: {str(exc)[:200]}"
        out.write(json.dumps({"status": status}) + "\n")
        out.flush()


if __name__ == "__main__":
    serve(sys.argv[1])
