"""Load the shared environment contract (tests/envs/env_contract.py) without sys.path edits."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

_PATH = Path(__file__).resolve().parents[1] / "env_contract.py"


def env_contract():
    """The ``env_contract`` module (the one pytest imported, if it did)."""
    mod = sys.modules.get("env_contract")
    if mod is not None and Path(mod.__file__).resolve() == _PATH:
        return mod
    spec = importlib.util.spec_from_file_location("env_contract", _PATH)
    mod = importlib.util.module_from_spec(spec)
    sys.modules["env_contract"] = mod
    spec.loader.exec_module(mod)
    return mod
