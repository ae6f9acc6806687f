"""What the export scripts share (export_monster.py, export_lightglue.py)."""

from __future__ import annotations

import sys
import types

import torch


def stand_in_for_missing_modules() -> None:
    """opt_einsum and cv2 are imported by MonSter's and LightGlue's modules but not needed to run
    the networks: stand in for them when missing (opt_einsum is not in Debian 12, and
    setup.sh does not install python3-opencv). opt_einsum.contract(equation, *operands) is torch.einsum; cv2's constants are
    names and its functions raise if ever called."""
    try:
        import opt_einsum  # noqa: F401
    except ImportError:
        stub = types.ModuleType("opt_einsum")
        stub.contract = torch.einsum  # MonSter calls contract(equation, *operands) only
        sys.modules["opt_einsum"] = stub
    try:
        import cv2  # noqa: F401
    except ImportError:
        stub = types.ModuleType("cv2")

        def attribute(name):
            if name.isupper():  # constants used as default arguments (cv2.INTER_CUBIC)
                return name
            if name.startswith("__"):
                raise AttributeError(name)

            def unavailable(*_args, **_kwargs):
                raise RuntimeError(f"cv2.{name}: OpenCV's Python module is not installed "
                                   "(the exported networks do not need it)")
            return unavailable
        stub.__getattr__ = attribute
        sys.modules["cv2"] = stub
