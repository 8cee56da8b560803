"""bundledna: the command line over ``descriptors``, ``retrieval`` and ``experiments``."""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("bundledna")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0.0.0"
