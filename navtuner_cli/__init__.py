"""NavTuner: learn to tune a hierarchical navigation stack online, in simulation."""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("navtuner")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0.0.0+unknown"

from navtuner_cli import _kernel_cache  # noqa: E402

_kernel_cache.check()

