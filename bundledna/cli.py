"""The ``bundledna`` command line: argument parsing, logging and exit codes.

Exit status: 0 on success, 1 on a user error (bad input or option; a one-line ``error: …`` on
stderr, no traceback), 2 on an internal failure. Results go to files or stdout; progress and
summaries go to stderr.
"""

from __future__ import annotations

import argparse
import importlib
import json
import logging
import sys

from descriptors.linalg.runtime import configure_process

from . import __version__

# Each module in bundledna.commands provides ``register(subparsers)``, which adds its parser
# and sets ``func`` (called with the parsed arguments, returning an exit status).
COMMANDS = (
    "spectrum",
    "flow",
    "demo",
    "hks",
    "fields",
    "index",
    "query",
    "evaluate",
    "cycles",
    "experiment",
)


class UsageError(Exception):
    """A user error detected by the command line itself."""


def _user_errors() -> tuple[type[BaseException], ...]:
    from descriptors.common.extras import MissingExtraError
    from descriptors.linalg.result import EigenSolverError

    return (
        UsageError,
        ValueError,
        FileNotFoundError,
        IsADirectoryError,
        PermissionError,
        EigenSolverError,
        MissingExtraError,
    )


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # argparse's own usage errors follow the same contract
        self.exit(1, f"error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="bundledna",
        description="Laplacian spectra of all real line bundles of triangle meshes: "
        "multi-bundle Shape-DNA, bundle heat kernel signatures, zero-set cycles, retrieval.",
    )
    parser.add_argument("--version", action="version", version=f"bundledna {__version__}")
    parser.add_argument("-v", "--verbose", action="store_true", help="log details on stderr")
    parser.add_argument("--debug", action="store_true", help="show tracebacks of failures")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    for name in COMMANDS:
        importlib.import_module(f"bundledna.commands.{name}").register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help, --version, or a usage error (already printed)
        return int(exc.code or 0)
    logging.basicConfig(
        level=logging.INFO if args.verbose else logging.WARNING,
        format="%(levelname)s: %(message)s",
        stream=sys.stderr,
    )
    # after parsing: --help, --version and usage errors tune nothing; before any command
    # imports cholespy, which fixes the BLAS CHOLMOD calls
    configure_process()
    if args.verbose:
        _log_provenance()
    # what --weld merged belongs to the summary the user asked for, whatever the log level:
    # its own handler prints it as a plain stderr line
    weld_log = logging.getLogger("descriptors.mesh.weld")
    weld_report = logging.StreamHandler(sys.stderr)
    weld_report.setFormatter(logging.Formatter("%(message)s"))
    weld_log.addHandler(weld_report)
    weld_log.setLevel(logging.INFO)
    weld_log.propagate = False
    try:
        return int(args.func(args) or 0)
    except KeyboardInterrupt:
        print("error: interrupted", file=sys.stderr)
        return 130
    except _user_errors() as exc:
        if args.debug:
            raise
        print(f"error: {_one_line(exc)}", file=sys.stderr)
        return 1
    except Exception as exc:  # the contract: one line, exit 2, no traceback unless --debug
        if _interrupted(exc):
            print("error: interrupted", file=sys.stderr)
            return 130
        if args.debug:
            raise
        print(f"internal error: {type(exc).__name__}: {_one_line(exc)}", file=sys.stderr)
        return 2
    finally:
        weld_log.removeHandler(weld_report)


def _log_provenance() -> None:
    """The package versions, factorization backend and BLAS of this run, on stderr."""
    from descriptors.provenance import provenance

    logging.getLogger("bundledna").info("provenance: %s", json.dumps(provenance()))


def _interrupted(exc: BaseException) -> bool:
    """Whether a Ctrl-C caused ``exc``: an extension module whose import it interrupted
    raises ``ImportError("initialization failed")`` from the KeyboardInterrupt."""
    seen: set[int] = set()
    while exc is not None and id(exc) not in seen:
        if isinstance(exc, KeyboardInterrupt):
            return True
        seen.add(id(exc))
        exc = exc.__cause__ or exc.__context__
    return False


def _one_line(exc: BaseException) -> str:
    text = str(exc).strip() or type(exc).__name__
    return " ".join(text.split())


if __name__ == "__main__":
    sys.exit(main())
