"""The SUMO process: the only place that imports or starts SUMO.

Backends: ``libsumo`` (SUMO in this process, fast) or ``traci`` (a ``sumo`` subprocess, needs
the ``eclipse-sumo`` wheel or ``SUMO_HOME``); ``"auto"`` takes libsumo and falls back to traci
when libsumo cannot be imported. **libsumo runs ONE simulation per process**: a
:class:`SumoProcess` on libsumo holds it until :meth:`SumoProcess.close`; starting a second
one for another owner meanwhile raises :class:`~ecoacc.errors.SimulatorError` (use
``backend="traci"`` for concurrent simulations).

Errors (SUMO's own split, kept): a recoverable ``TraCIException`` becomes
:class:`~ecoacc.errors.SimulatorError`; a ``FatalTraCIError`` (SUMO died) becomes
:class:`SumoFatalError` and the simulation is closed.
"""

from __future__ import annotations

import itertools
import os
import shutil
import threading
from collections.abc import Callable
from pathlib import Path
from typing import Any

from ecoacc.errors import SimulatorError

BACKENDS = ("auto", "libsumo", "traci")
SUMO_INSTALL_HINT = "pip install 'ecoacc[sumo]' (libsumo==1.28.*)"

_LIBSUMO_LOCK = threading.Lock()
_libsumo_owner: list[int] = []  # id() of the owner holding the process's libsumo


class SumoFatalError(SimulatorError):
    """SUMO itself failed (process died, fatal error); the simulation was closed."""


def resolve_backend(backend: str) -> str:
    """``"libsumo"`` or ``"traci"`` for a backend option (``"auto"``: libsumo if importable)."""
    if backend != "auto":
        return backend
    try:
        import libsumo  # noqa: F401
    except ImportError:
        return "traci"
    return "libsumo"


def sumo_tool(name: str) -> str | None:
    """The path of a SUMO executable (``sumo``, ``netconvert``): from the eclipse-sumo wheel, then
    ``$SUMO_HOME/bin``, then PATH; ``None`` when there is none."""
    homes = []
    try:
        import sumo  # the eclipse-sumo wheel

        home = getattr(sumo, "SUMO_HOME", None)  # None: some other "sumo" (a folder on sys.path)
        if home:
            homes.append(Path(home))
    except ImportError:
        pass
    if os.environ.get("SUMO_HOME"):
        homes.append(Path(os.environ["SUMO_HOME"]))
    for home in homes:
        cand = home / "bin" / name
        if cand.exists():
            return str(cand)
    return shutil.which(name)


def sumo_binary() -> str:
    """The ``sumo`` executable for the traci backend."""
    exe = sumo_tool("sumo")
    if exe is None:
        raise SimulatorError(
            "the traci backend needs the 'sumo' binary: pip install 'eclipse-sumo==1.28.*' or put "
            "SUMO on PATH; or use backend='libsumo'"
        )
    return exe


class SumoProcess:
    """A running SUMO simulation (libsumo module or traci connection) and its cleanup.

    Parameters
    ----------
    backend : {"libsumo", "traci"}
        A resolved backend (:func:`resolve_backend`).
    owner : int
        Identity of the owner (``id(obj)``): libsumo refuses a second owner.
    cmd : list of str
        SUMO's command-line arguments (without the binary).
    """

    _labels = itertools.count()

    def __init__(self, backend: str, owner: int, cmd: list[str]) -> None:
        self.backend = backend
        self._owner = owner
        self.api: Any = None
        self._fatal: tuple[type, ...] = ()
        self.recoverable: tuple[type, ...] = ()
        if backend == "libsumo":
            self._start_libsumo(cmd)
        else:
            self._start_traci(cmd)

    def _start_libsumo(self, cmd: list[str]) -> None:
        try:
            import libsumo
        except ImportError as exc:
            raise SimulatorError(f"libsumo is not installed ({exc}); {SUMO_INSTALL_HINT}") from None
        with _LIBSUMO_LOCK:
            if _libsumo_owner and _libsumo_owner[0] != self._owner:
                raise SimulatorError(
                    "libsumo runs one simulation per process and another SumoCorridorEnv holds "
                    "it; close() or release() that environment first, or use "
                    "SumoOptions(backend='traci') for concurrent environments"
                )
            _libsumo_owner[:] = [self._owner]
        self._fatal = (libsumo.FatalTraCIError,)
        self.recoverable = (libsumo.TraCIException,)
        try:
            libsumo.start(["sumo", *cmd])
        except Exception as exc:
            self._release_libsumo()
            raise SimulatorError(f"SUMO (libsumo) failed to start: {exc}") from None
        self.api = libsumo

    def _start_traci(self, cmd: list[str]) -> None:
        try:
            import traci
        except ImportError as exc:
            raise SimulatorError(f"traci is not installed ({exc}); {SUMO_INSTALL_HINT}") from None
        binary = sumo_binary()
        label = f"ecoacc-{next(self._labels)}"
        self._fatal = (traci.FatalTraCIError,)
        self.recoverable = (traci.TraCIException,)
        try:
            traci.start([binary, *cmd], label=label, numRetries=20, stdout=None)
            self.api = traci.getConnection(label)
        except Exception as exc:
            raise SimulatorError(f"SUMO (traci, {binary}) failed to start: {exc}") from None

    def call(self, fn: Callable[..., Any], *args: Any) -> Any:
        """Run a SUMO call, mapping its errors (recoverable vs fatal)."""
        try:
            return fn(*args)
        except self._fatal as exc:
            self.close()
            raise SumoFatalError(f"SUMO died: {exc}") from None
        except self.recoverable as exc:
            name = getattr(fn, "__name__", fn)
            raise SimulatorError(f"SUMO refused {name}{args}: {exc}") from None

    def close(self) -> None:
        """Stop the simulation (idempotent; a libsumo process is free again afterwards)."""
        api, self.api = self.api, None
        if api is None:
            return
        try:
            api.close()
        except Exception:  # noqa: BLE001 - closing a dead simulation must not mask the cause
            pass
        finally:
            if self.backend == "libsumo":
                self._release_libsumo()

    def _release_libsumo(self) -> None:
        with _LIBSUMO_LOCK:
            if _libsumo_owner and _libsumo_owner[0] == self._owner:
                _libsumo_owner.clear()
