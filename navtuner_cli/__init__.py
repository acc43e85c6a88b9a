"""NavTuner: learn to tune a hierarchical navigation stack online, in simulation."""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("navtuner")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0.0.0+unknown"

from navtuner_cli import _kernel_cache  # noqa: E402

_kernel_cache.check()


# The gymnasium environment "navtuner_cli:NavTuner-v0" (navtuner_cli.learn.env).
# gymnasium.make imports this package and then looks the id up, so the id must
# be registered whenever both are loaded, in either order; importing gymnasium
# here would slow every CLI start instead, so registration waits for it.
ENV_ID = "NavTuner-v0"


def _register_env(gymnasium) -> None:
    if ENV_ID not in gymnasium.registry:
        gymnasium.register(id=ENV_ID, entry_point="navtuner_cli.learn.env:NavTunerEnv")


def _install_env_hook() -> None:
    import importlib.abc
    import importlib.util
    import sys

    if "gymnasium" in sys.modules:
        _register_env(sys.modules["gymnasium"])
        return

    class _Loader(importlib.abc.Loader):
        def __init__(self, inner):
            self.inner = inner

        def create_module(self, spec):
            return self.inner.create_module(spec)

        def exec_module(self, module):
            self.inner.exec_module(module)
            _register_env(module)

    class _Finder(importlib.abc.MetaPathFinder):
        def find_spec(self, name, path=None, target=None):
            if name != "gymnasium":
                return None
            sys.meta_path.remove(self)
            spec = importlib.util.find_spec(name)
            if spec is not None and spec.loader is not None:
                spec.loader = _Loader(spec.loader)
            return spec

    sys.meta_path.insert(0, _Finder())


_install_env_hook()
