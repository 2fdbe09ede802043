"""Optional dependencies: a missing one is one line saying which extra to install.

>>> require("math", "render").__name__
'math'
"""

from __future__ import annotations

import importlib
from types import ModuleType

__all__ = ["MissingExtra", "require", "EXTRA_OF", "TORCH_EXTRAS"]

EXTRA_OF = {  # module -> the ss2d-vision extra that installs it
    "matplotlib": "render",
    "torch": "torch",
    "safetensors": "torch",
    "stable_baselines3": "rl",
    "ray": "ray",
    "tyro": "experiments",
    "mutmut": "dev",
}
TORCH_EXTRAS = ("torch", "study", "rl", "experiments", "dev")  # extras that pull torch (a CUDA build by default)


class MissingExtra(ImportError):
    """An optional package is not installed; the message names the pip command that installs it."""


def require(module: str, extra: str | None = None, *, what: str | None = None) -> ModuleType:
    """Import ``module`` or raise :class:`MissingExtra` with one line naming the extra to install."""
    try:
        return importlib.import_module(module)
    except ImportError as exc:
        top = module.split(".")[0]
        if exc.name is not None and exc.name.split(".")[0] != top:
            raise  # a broken installation of something else: keep the real error
        extra = extra or EXTRA_OF.get(top, "dev")
        need = f"{what} needs {top}" if what else f"{top} is not installed"
        hint = f"{need}: pip install 'ss2d-vision[{extra}]'"
        if extra in TORCH_EXTRAS:
            hint += " (CPU torch first: pip install torch --index-url https://download.pytorch.org/whl/cpu)"
        raise MissingExtra(hint) from None
