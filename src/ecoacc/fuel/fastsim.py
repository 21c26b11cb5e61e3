"""Equivalent fuel of a driven speed trace (paper §IV-A, Fig. 6 caption), with NREL FASTSim 3.

The closed loop measures wheel energy (the planner's proxy, paper eq. 7); the paper reports the
*equivalent fuel* of its PHEV: gasoline burnt plus battery energy converted at 33.7 kWh of
electricity per gallon of gasoline (EPA's MPGe equivalence, paper ref. [friedman2014analysis]).
Here the speed trace is replayed through FASTSim 3.1 with the 2016 Hyundai Sonata PHEV of the
``arcadia`` scenario (package data ``data/fastsim``), and

    fuel_equiv_g = fuel_g + battery_kwh * GASOLINE_G_PER_KWH,

with ``fuel_g`` the gasoline energy FASTSim burns converted with the same 33.7 kWh/gal, and
``battery_kwh`` the net chemical energy taken out of the battery (negative when the engine
charged it, which then counts as a credit).

Choices, and why
- **1 s steps.** The trace (0.2 s, the ACC period) is resampled to 1 s before FASTSim: FASTSim's
  vehicle models and standard cycles are made at 1 s, and the result depends on the step (on
  the arcadia ACC-only trace in charge-depleting mode the fuel grows by ~20 % and the equivalent
  fuel by ~6 % from 1 s to 0.2 s; other traces shift by up to ~15 %). Resampling is linear
  interpolation of speed in time.
- **Charge-sustaining start, SOC 0.17** (:data:`DEFAULT_SOC_START`). The paper's SOC "remains
  almost constant" and its battery term is < 1 g: the car ran charge-sustaining. FASTSim's
  ``SimDrive.run()`` resets a PHEV to ``max_soc`` 0.90 (charge-depleting: a 2.6 km trip then
  runs almost on electricity, ~3 g fuel + 0.30 kWh), so :func:`fuel_from_trace` uses
  ``run_once()`` from an explicit SOC. This vehicle's power-split controller holds the SOC
  just above ``min_soc`` 0.15: on arcadia traces it ends at 0.169 from any start in
  [0.16, 0.18], on UDDS at 0.177. Starting at 0.17 keeps the battery term near zero (≈ 1 g),
  as in the paper. The equivalent fuel is sensitive to the start SOC (about -2.5 g per +0.001
  here, because engine charging costs more fuel than the 33.7 kWh/gal credit returns), so
  compare controllers at the same start SOC.
- **Trace misses are allowed** (``trace_miss_opts: Allow``): FASTSim's default ``Error``
  aborts on some closed-loop traces; the achieved speed is checked afterwards and a miss
  larger than :data:`TRACE_MISS_TOL_MPS` gives ``status="trace_missed"`` (values kept).

FASTSim is optional (``pip install 'ecoacc[fuel]'``). Without it every value is ``None`` and
``status="unavailable"`` with the install hint: no number is ever made up.

**Import.** ``import fastsim`` runs the package's ``__init__``, which imports pandas, polars and
plotly for its plotting and dataframe helpers: about half a second, more than the rest of an
``ecoacc run`` needs to start. What this module calls (``Vehicle``, ``Cycle``, ``SimParams``,
``SimDrive`` and their ``to_msg_pack``/``from_msg_pack`` serialisation) all lives in FASTSim's
compiled core ``fastsim.fastsim``, so :func:`_fastsim_api` loads that extension by itself (a few
ms), unless ``fastsim`` is already imported, and falls back to ``import fastsim`` if the core
cannot be found or loaded that way. The dict conversions are the msgpack round trips that
FASTSim's own ``to_dict``/``from_dict`` perform, so the numbers are the same either way
(``tests/fuel/test_fuel.py`` checks it on a trace).
"""

from __future__ import annotations

import functools
import importlib.machinery
import importlib.metadata
import importlib.util
import math
import os
import sys
import types
from dataclasses import dataclass
from importlib import resources

import numpy as np

from ecoacc.errors import ConfigError
from ecoacc.units import J_PER_KWH

GASOLINE_KWH_PER_GAL = (
    33.7  # [kWh/gal] electricity equivalent to one gallon (EPA MPGe; paper Fig. 6)
)
GASOLINE_DENSITY_KG_PER_L = 0.749  # [kg/L] gasoline at 15 degC
LITRES_PER_GALLON = 3.785411784  # [L/gal] US gallon
GASOLINE_G_PER_GAL = GASOLINE_DENSITY_KG_PER_L * LITRES_PER_GALLON * 1000.0  # [g/gal] = 2835.3
GASOLINE_G_PER_KWH = GASOLINE_G_PER_GAL / GASOLINE_KWH_PER_GAL  # [g/kWh] = 84.13

FASTSIM_DT_S = 1.0  # [s] step of the trace given to FASTSim
DEFAULT_SOC_START = 0.17  # [-] charge-sustaining start (see the module docstring)
TRACE_MISS_TOL_MPS = 0.5  # [m/s] achieved-vs-requested speed beyond which a trace counts as missed
VEHICLE_FILE = "2016_Hyundai_Sonata_PHEV_f3.yaml"
FASTSIM_INSTALL_HINT = "FASTSim is not installed; install it with: pip install 'ecoacc[fuel]'"

#: Summary keys that :func:`ecoacc.experiments.runs.run_one` attaches to every run.
SUMMARY_FIELDS = ("fuel_equiv_g", "fuel_g", "battery_kwh", "soc_start", "soc_end")


@dataclass(frozen=True)
class FuelResult:
    """Outcome of :func:`fuel_from_trace`. Numbers are ``None`` unless ``status`` is ok/missed.

    ``soc_trace`` is ``(t_s, soc)`` at the 1 s FASTSim steps; ``cumulative`` is
    ``(t_s, fuel_g, fuel_equiv_g)``, the running totals (paper Fig. 6's area chart).
    """

    fuel_g: float | None
    battery_kwh: float | None
    fuel_equiv_g: float | None
    soc_start: float | None
    soc_end: float | None
    soc_trace: tuple[np.ndarray, np.ndarray] | None
    status: str  # "ok", "trace_missed", "unavailable" (FASTSim missing), "error" (FASTSim failed)
    message: str
    cumulative: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None

    @property
    def success(self) -> bool:
        return self.status in ("ok", "trace_missed")

    def summary_fields(self) -> dict:
        """The fields attached to a run summary (plus ``fuel_status`` and ``fuel_message``)."""
        out = {k: getattr(self, k) for k in SUMMARY_FIELDS}
        out["fuel_status"] = self.status
        out["fuel_message"] = self.message
        return out


def fastsim_available() -> bool:
    """True when FASTSim 3 can be loaded."""
    return _fastsim_api() is not None


def _load_core() -> types.ModuleType | None:
    """FASTSim's compiled core ``fastsim.fastsim`` loaded without the package's ``__init__``.

    None when the package is not installed (or made unimportable through ``sys.modules``); the
    caller then tries the full import. The interpreter keeps one instance of an extension
    module, so a later ``import fastsim`` binds the same classes.
    """
    try:
        spec = importlib.util.find_spec("fastsim")
    except (ImportError, ValueError):
        return None
    if spec is None or not spec.submodule_search_locations:
        return None
    for folder in spec.submodule_search_locations:
        for suffix in importlib.machinery.EXTENSION_SUFFIXES:
            path = os.path.join(folder, "fastsim" + suffix)
            if not os.path.isfile(path):
                continue
            core_spec = importlib.util.spec_from_file_location("fastsim.fastsim", path)
            if core_spec is None or core_spec.loader is None:
                continue
            core = importlib.util.module_from_spec(core_spec)
            core_spec.loader.exec_module(core)
            return core
    return None


@functools.lru_cache(maxsize=1)
def _fastsim_api() -> types.SimpleNamespace | None:
    """FASTSim's classes and version, or None when FASTSim is not installed (once per process)."""
    module = sys.modules.get("fastsim")
    if module is None and "fastsim" not in sys.modules:
        try:
            module = _load_core()
        except Exception:  # an unexpected layout of the package: use its public import
            module = None
    if module is None:
        try:
            import fastsim as module
        except ImportError:
            return None
    try:
        import msgpack
    except ImportError:  # a FASTSim dependency; without it FASTSim itself cannot convert
        return None
    try:
        version = importlib.metadata.version("fastsim")
    except importlib.metadata.PackageNotFoundError:
        version = getattr(module, "__version__", "unknown")
    return types.SimpleNamespace(
        Vehicle=module.Vehicle,
        Cycle=module.Cycle,
        SimParams=module.SimParams,
        SimDrive=module.SimDrive,
        to_dict=lambda obj: msgpack.loads(obj.to_msg_pack()),
        from_dict=lambda cls, d: cls.from_msg_pack(msgpack.packb(d), skip_init=False),
        version=version,
    )


def _null(status: str, message: str, soc_start: float | None = None) -> FuelResult:
    return FuelResult(None, None, None, soc_start, None, None, status, message)


@functools.lru_cache(maxsize=1)
def _vehicle_dict() -> dict:
    """The Sonata PHEV as FASTSim's dict (parsed once per process)."""
    api = _fastsim_api()
    path = resources.files("ecoacc.data").joinpath("fastsim", VEHICLE_FILE)
    with resources.as_file(path) as p:
        return api.to_dict(api.Vehicle.from_file(str(p)))


def resample(
    t_s: np.ndarray, y: np.ndarray, dt_s: float = FASTSIM_DT_S
) -> tuple[np.ndarray, np.ndarray]:
    """``y(t)`` linearly interpolated on ``t_s[0] + k dt_s`` up to ``t_s[-1]`` (k = 0, 1, ...)."""
    n = int(math.floor((t_s[-1] - t_s[0]) / dt_s + 1e-9)) + 1
    tt = t_s[0] + dt_s * np.arange(n)
    return tt, np.interp(tt, t_s, y)


def fuel_from_trace(t_s, v_mps, *, soc_start: float | None = None, grade=None) -> FuelResult:
    """Gasoline, battery energy and equivalent fuel of a speed trace, by FASTSim 3.

    Parameters
    ----------
    t_s, v_mps : array_like
        Increasing times [s] and speeds [m/s] of the trace (e.g. the closed loop's 0.2 s trace).
    soc_start : float, optional
        Battery state of charge at the start [-], in [min_soc, max_soc] = [0.15, 0.90];
        default :data:`DEFAULT_SOC_START` (charge-sustaining).
    grade : float or array_like, optional
        Road grade [rise/run, uphill > 0], a constant or one value per trace sample; default flat.

    Returns
    -------
    FuelResult
        ``status="unavailable"`` with the install hint when FASTSim is not installed;
        ``status="error"`` with FASTSim's message when it fails. Never raises for either.

    Raises
    ------
    ConfigError
        For inconsistent inputs (lengths, non-increasing times, SOC out of range).
    """
    t = np.asarray(t_s, dtype=float)
    v = np.asarray(v_mps, dtype=float)
    if t.ndim != 1 or v.shape != t.shape or len(t) < 2:
        raise ConfigError(
            "v_mps", f"shape {v.shape}", f"a 1-D array as long as t_s ({t.shape}), >= 2 samples"
        )
    if np.any(np.diff(t) <= 0.0) or not np.all(np.isfinite(t)) or not np.all(np.isfinite(v)):
        raise ConfigError(
            "t_s", "non-increasing or non-finite values", "strictly increasing finite times"
        )
    soc0 = DEFAULT_SOC_START if soc_start is None else float(soc_start)
    api = _fastsim_api()
    if api is None:
        return _null("unavailable", FASTSIM_INSTALL_HINT, soc0)
    veh = _vehicle_dict()
    res_cfg = veh["pt_type"]["PHEV"]["res"]
    if not (res_cfg["min_soc"] <= soc0 <= res_cfg["max_soc"]):
        raise ConfigError(
            "soc_start", soc0, f"a state of charge in [{res_cfg['min_soc']}, {res_cfg['max_soc']}]"
        )
    tt, vv = resample(t, np.maximum(v, 0.0))
    cyc = {"time_seconds": (tt - tt[0]).tolist(), "speed_meters_per_second": vv.tolist()}
    if grade is not None:
        g = (
            np.broadcast_to(np.asarray(grade, dtype=float), t.shape)
            if np.ndim(grade)
            else np.full(t.shape, float(grade))
        )
        cyc["grade"] = np.interp(tt, t, g).tolist()
    try:
        d = dict(veh)
        d["pt_type"] = {
            "PHEV": {
                **veh["pt_type"]["PHEV"],
                "res": {**res_cfg, "state": {**res_cfg["state"], "soc": soc0}},
            }
        }
        params = api.to_dict(api.SimParams.default())
        params["trace_miss_opts"] = "Allow"
        sd = api.SimDrive(
            api.from_dict(api.Vehicle, d),
            api.from_dict(api.Cycle, cyc),
            api.from_dict(api.SimParams, params),
        )
        sd.run_once()  # not run(): that resets a PHEV to max_soc (charge-depleting)
        out = api.to_dict(sd)["veh"]
    except BaseException as exc:  # FASTSim raises Rust panics as BaseException subclasses
        if isinstance(exc, KeyboardInterrupt | SystemExit):
            raise
        return _null(
            "error", f"FASTSim failed: {type(exc).__name__}: {str(exc).splitlines()[0][:300]}", soc0
        )
    ph = out["pt_type"]["PHEV"]
    fuel_j = np.asarray(ph["fc"]["history"]["energy_fuel_joules"], dtype=float)
    chem_j = np.asarray(ph["res"]["history"]["energy_out_chemical_joules"], dtype=float)
    soc = np.asarray(ph["res"]["history"]["soc"], dtype=float)
    t_hist = tt[0] + np.asarray(out["history"]["time_seconds"], dtype=float)
    fuel_g_cum = fuel_j / J_PER_KWH * GASOLINE_G_PER_KWH
    equiv_g_cum = fuel_g_cum + chem_j / J_PER_KWH * GASOLINE_G_PER_KWH
    miss = float(np.max(np.abs(np.asarray(out["history"]["speed_ach_meters_per_second"]) - vv)))
    status, message = (
        "ok",
        f"FASTSim {api.version}, {VEHICLE_FILE}, {len(tt)} steps of {FASTSIM_DT_S:g} s",
    )
    if miss > TRACE_MISS_TOL_MPS:
        status = "trace_missed"
        message += f"; trace missed by up to {miss:.2f} m/s"
    return FuelResult(
        fuel_g=float(fuel_g_cum[-1]),
        battery_kwh=float(chem_j[-1] / J_PER_KWH),
        fuel_equiv_g=float(equiv_g_cum[-1]),
        soc_start=soc0,
        soc_end=float(soc[-1]),
        soc_trace=(t_hist, soc),
        status=status,
        message=message,
        cumulative=(t_hist, fuel_g_cum, equiv_g_cum),
    )


def fuel_for_trace_of_run(trace, scenario) -> FuelResult:
    """:func:`fuel_from_trace` of a closed-loop trace, with the scenario's road grade."""
    t, v = trace.array("t_s"), trace.array("v_mps")
    if len(t) < 2:
        return _null("error", "trace shorter than 2 samples")
    grade = None
    if scenario.road.grade is not None:
        grade = np.tan([scenario.road.grade_rad_at(s) for s in trace.array("s_m")])
    return fuel_from_trace(t, v, grade=grade)
