"""Real controller logs in: the ATSPM parquet format, the Indiana CSV, and detector configs.

Two log formats (:data:`ecoacc.choices.SIGNAL_LOG_FORMATS`), both one event per row:

- ``indiana-csv``: the Indiana high-resolution CSV of :mod:`ecoacc.history.atspm`
  (``timestamp,event_code,parameter``, or an ATSPM export
  ``SignalID,Timestamp,EventCode,EventParam``);
- ``atspm-parquet``: the raw-data table of the ``atspm`` package (columns ``TimeStamp``,
  ``DeviceId``, ``EventId``, ``Parameter``; any row order), which may hold several
  controllers.

A log with several controllers needs the device id of one (``device``); a log of one
controller may leave it out. Times are seconds since midnight of the first event's day (as
:func:`~ecoacc.history.atspm.read_atspm` does), so the logs of one corridor recorded over the
same period share one clock.

Detector configuration: the ``atspm`` package's table (``DeviceId``, ``Phase``, ``Parameter`` =
detector channel, ``Function``), parquet or CSV. The stop-bar detectors of a phase are the rows
whose function is one of :data:`STOP_BAR_FUNCTIONS`; advance (upstream) detectors and the
yellow/red-actuation ones are not used.

Parquet and CSV tables are read with DuckDB (``pip install "ecoacc[history]"``), imported when
used.
"""

from __future__ import annotations

from datetime import datetime, timedelta
from pathlib import Path

import numpy as np

from ecoacc.choices import SIGNAL_LOG_FORMATS
from ecoacc.errors import ConfigError
from ecoacc.history.atspm import SignalLog, read_atspm

STOP_BAR_FUNCTIONS = ("presence", "stop bar count")  # detector functions at the stop bar
_LOG_COLUMNS = ("TimeStamp", "DeviceId", "EventId", "Parameter")
_CONFIG_COLUMNS = ("DeviceId", "Phase", "Parameter", "Function")
_SUFFIX_FORMATS = {".csv": "indiana-csv", ".parquet": "atspm-parquet", ".pq": "atspm-parquet"}
_US_PER_S = 1e6
_EPOCH = datetime(1970, 1, 1)  # DuckDB's epoch_us of a timestamp without time zone


def _duckdb():
    try:
        import duckdb
    except ImportError:  # pragma: no cover - the [history] extra installs it
        raise ConfigError("format", "atspm-parquet",
                          'a log format whose reader is installed: pip install "ecoacc[history]" '
                          "(duckdb)") from None
    return duckdb


def log_format(path: Path | str, fmt: str | None = None) -> str:
    """The log format: ``fmt`` when given (checked), else from the file's suffix."""
    if fmt is None:
        fmt = _SUFFIX_FORMATS.get(Path(path).suffix.lower())
        if fmt is None:
            raise ConfigError("format", f"(from {Path(path).name})",
                              "one of " + ", ".join(SIGNAL_LOG_FORMATS)
                              + " (give --format for a file not named .csv or .parquet)")
    if fmt not in SIGNAL_LOG_FORMATS:
        raise ConfigError("format", fmt, "one of " + ", ".join(SIGNAL_LOG_FORMATS))
    return fmt


def read_signal_log(path: Path | str, fmt: str | None = None, device: int | None = None) -> SignalLog:
    """One controller's events from a log of either format (module docstring).

    Raises
    ------
    ConfigError
        For an unknown format, an unreadable file, missing columns, no events, a ``device``
        that is not in the log, or a log of several devices without ``device``.
    """
    fmt = log_format(path, fmt)
    if fmt == "indiana-csv":
        return read_atspm(path, device=device)
    return read_atspm_parquet(path, device=device)


def _query(path: Path, sql: str, what: str, columns: tuple[str, ...]) -> dict[str, np.ndarray]:
    duckdb = _duckdb()
    if not path.is_file():
        raise ConfigError(what, str(path), "an existing file")
    reader = "read_csv_auto" if path.suffix.lower() == ".csv" else "read_parquet"
    con = duckdb.connect()
    try:
        try:
            names = [r[0] for r in con.execute(f"DESCRIBE SELECT * FROM {reader}(?)", [str(path)]).fetchall()]
        except duckdb.Error as exc:
            raise ConfigError(what, str(path), f"a readable {reader[5:]} table ({exc})") from None
        missing = [c for c in columns if c not in names]
        if missing:
            raise ConfigError(what, str(path), f"a table with the columns {', '.join(columns)} "
                              f"(missing {', '.join(missing)}; found {', '.join(names)})")
        try:
            return con.execute(sql.format(reader=reader), [str(path)]).fetchnumpy()
        except duckdb.Error as exc:
            raise ConfigError(what, str(path), f"a table of the documented column types ({exc})") from None
    finally:
        con.close()


def _pick_device(devices: np.ndarray, device: int | None, source: str) -> int:
    present = sorted({int(d) for d in devices})
    if device is None:
        if len(present) != 1:
            raise ConfigError("signal", None, f"the device id of one controller in {source}: one of "
                              + ", ".join(map(str, present)))
        return present[0]
    if int(device) not in present:
        raise ConfigError("signal", device, f"a device id in {source}: "
                          + ", ".join(map(str, present[:20])) + (" ..." if len(present) > 20 else ""))
    return int(device)


def read_atspm_parquet(path: Path | str, device: int | None = None) -> SignalLog:
    """One controller's events from an ``atspm`` raw-data parquet file (module docstring)."""
    path = Path(path)
    data = _query(path, "SELECT epoch_us(TimeStamp) AS t_us, DeviceId, EventId, Parameter "
                  "FROM {reader}(?) ORDER BY t_us", "log", _LOG_COLUMNS)
    if len(data["t_us"]) == 0:
        raise ConfigError("log", str(path), "a log with at least one event row")
    dev = _pick_device(data["DeviceId"], device, str(path))
    m = np.asarray(data["DeviceId"]) == dev
    t_us = np.asarray(data["t_us"], dtype=np.int64)[m]
    first = _EPOCH + timedelta(microseconds=int(t_us.min()))
    start = first.replace(hour=0, minute=0, second=0, microsecond=0)
    t0_us = (start - _EPOCH) // timedelta(microseconds=1)
    order = np.argsort(t_us, kind="stable")
    return SignalLog(
        t_s=(t_us[order] - t0_us) / _US_PER_S,
        code=np.asarray(data["EventId"], dtype=int)[m][order],
        parameter=np.asarray(data["Parameter"], dtype=int)[m][order],
        start=start, source=f"{path} (device {dev})", device=dev,
    )


def read_detector_channels(path: Path | str, phase: int, device: int | None = None) -> tuple[int, ...]:
    """The stop-bar detector channels of ``phase`` in an ``atspm`` detector config table.

    Raises
    ------
    ConfigError
        For an unreadable table, a device not in it, or a phase without a stop-bar detector.
    """
    path = Path(path)
    data = _query(path, "SELECT DeviceId, Phase, Parameter, lower(trim(Function)) AS f FROM {reader}(?)",
                  "detectors", _CONFIG_COLUMNS)
    if len(data["DeviceId"]) == 0:
        raise ConfigError("detectors", str(path), "a detector table with at least one row")
    dev = _pick_device(data["DeviceId"], device, str(path))
    m = (np.asarray(data["DeviceId"]) == dev) & (np.asarray(data["Phase"]) == phase)
    funcs = np.asarray(data["f"], dtype=object)
    stop = m & np.isin(funcs, STOP_BAR_FUNCTIONS)
    if not stop.any():
        found = sorted({str(f) for f in funcs[m]})
        phases = sorted({int(p) for p in np.asarray(data["Phase"])[np.asarray(data["DeviceId"]) == dev]})
        why = (f"phase {phase} has only: {', '.join(found)}" if found
               else f"phases with detectors: {', '.join(map(str, phases))}")
        raise ConfigError("phase", phase, f"a phase with a stop-bar detector ({' or '.join(STOP_BAR_FUNCTIONS)}) "
                          f"of device {dev} in {path}; {why}")
    return tuple(sorted({int(c) for c in np.asarray(data["Parameter"])[stop]}))
