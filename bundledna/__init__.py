"""bundledna: the command line over ``descriptors``, ``retrieval`` and ``experiments``."""

from descriptors.common.provenance import package_version

# a source tree that is not installed has no version
__version__ = package_version("bundledna") or "0.0.0"
