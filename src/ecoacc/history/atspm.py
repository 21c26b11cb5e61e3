"""Signal controller event logs in the ATSPM / Indiana high-resolution format.

One CSV file per intersection, one event per row, ``timestamp,event_code,parameter`` (a header
row is optional; ATSPM exports with ``SignalID,Timestamp,EventCode,EventParam`` columns are read
too: with a signal id column a file may hold several controllers, and ``device`` picks one).
Timestamps are written as ``YYYY-MM-DD HH:MM:SS.fff``;
``MM/DD/YYYY HH:MM:SS[.f]`` (the ATSPM export format) is also read.

Event codes we write (Indiana Traffic Signal Hi Resolution Data Logger Enumerations,
Sturdevant et al. 2012, INDOT/Purdue), parameter in brackets:

====  =========================================================================
1     phase begin green [phase]
8     phase begin yellow clearance [phase]
10    phase begin red clearance [phase] (the yellow ended)
11    phase end red clearance [phase] (the all-red after it ended)
81    detector off [detector channel]
82    detector on [detector channel]
====  =========================================================================

Phases: 2 = the main road in the ego's direction (eastbound), 4 = the side street. Detector
channels: 1 = stop-bar loop of the right (ego) lane, 2 = of the left lane. Other codes in a
user's log are kept by :func:`read_atspm` and ignored by the estimation.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from datetime import datetime, timedelta
from pathlib import Path

import numpy as np

from ecoacc.errors import ConfigError

EVENT_BEGIN_GREEN = 1
EVENT_BEGIN_YELLOW = 8
EVENT_BEGIN_RED_CLEARANCE = 10
EVENT_END_RED_CLEARANCE = 11
EVENT_DETECTOR_OFF = 81
EVENT_DETECTOR_ON = 82
# NEMA phase numbers (ATSPM convention: 2/6 main road, 4/8 side street)
MAIN_PHASE = 2  # NEMA phase of the main road in the ego's direction (eastbound)
SIDE_PHASE = 4  # NEMA phase of the side street
DEFAULT_START = datetime(2019, 5, 7, 16, 0, 0)  # a weekday evening peak (log time origin)
TIME_FORMAT = "%Y-%m-%d %H:%M:%S.%f"
READ_FORMATS = ("%m/%d/%Y %H:%M:%S.%f", "%m/%d/%Y %H:%M:%S")
MAX_EVENT_CODE = 65535  # the Indiana enumeration is one byte; controllers and ATSPM tools add
# codes beyond it (the atspm package's sample has 301-503), kept and ignored by the estimation
MAX_PARAMETER = 255
HEADER = ("timestamp", "event_code", "parameter")
_HEADER_ALIASES = {
    "timestamp": "timestamp",
    "eventcode": "event_code",
    "event_code": "event_code",
    "eventparam": "parameter",
    "event_param": "parameter",
    "parameter": "parameter",
    "signalid": "device",
    "signal_id": "device",
    "deviceid": "device",
    "device_id": "device",
}


@dataclass(frozen=True)
class SignalLog:
    """The events of one intersection: times [s] since ``start``, codes and parameters."""

    t_s: np.ndarray  # float, non-decreasing
    code: np.ndarray  # int
    parameter: np.ndarray  # int
    start: datetime = DEFAULT_START
    source: str = ""  # file it was read from
    device: int | None = None  # controller (signal) id, where the log names it

    def __len__(self) -> int:
        return len(self.t_s)

    def select(self, code: int, parameter: int | None = None) -> np.ndarray:
        """Times of the events with ``code`` (and ``parameter``)."""
        m = self.code == code
        if parameter is not None:
            m &= self.parameter == parameter
        return self.t_s[m]

    @classmethod
    def from_rows(cls, rows, start: datetime = DEFAULT_START, source: str = "") -> SignalLog:
        """From ``(t_s, code, parameter)`` rows (sorted stably by time)."""
        arr = list(rows)
        t = np.array([r[0] for r in arr], dtype=float)
        order = np.argsort(t, kind="stable")
        return cls(
            t_s=t[order],
            code=np.array([r[1] for r in arr], dtype=int)[order],
            parameter=np.array([r[2] for r in arr], dtype=int)[order],
            start=start,
            source=source,
        )


def write_atspm(path: Path | str, log: SignalLog) -> Path:
    """Write ``log`` as an ATSPM high-resolution CSV (with a header row)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(path.suffix + ".tmp")
    with tmp.open("w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(HEADER)
        for t, c, p in zip(log.t_s, log.code, log.parameter, strict=True):
            stamp = (log.start + timedelta(seconds=round(float(t), 3))).strftime(TIME_FORMAT)
            w.writerow((stamp[:-3], int(c), int(p)))  # milliseconds
    tmp.replace(path)
    return path


def _parse_time(text: str) -> datetime:
    text = text.strip()
    try:
        return datetime.fromisoformat(text)
    except ValueError:
        pass
    for fmt in READ_FORMATS:
        try:
            return datetime.strptime(text, fmt)
        except ValueError:
            continue
    raise ValueError(text)


def read_atspm(path: Path | str, device: int | None = None) -> SignalLog:
    """Read one intersection's ATSPM high-resolution CSV (ours or a real export).

    ``device``: with a signal id column (``SignalID``), the controller whose rows are read
    (required when the file holds several); without one the whole file is one controller and
    ``device`` is not checked.

    Raises
    ------
    ConfigError
        Naming the file and line, for a missing file, a bad timestamp, a non-integer or
        out-of-range code/parameter, a wrong column count, or time going backwards; naming
        ``signal`` for a device not in the file, or several devices without ``device``.
    """
    path = Path(path)
    try:
        text = path.read_text("utf-8-sig")
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(str(path), "(unreadable)", f"a readable UTF-8 CSV file ({exc})") from None
    cols = {"timestamp": 0, "event_code": 1, "parameter": 2}
    times: list[datetime] = []
    codes: list[int] = []
    params: list[int] = []
    devices: list[str] = []
    for lineno, row in enumerate(csv.reader(text.splitlines()), start=1):
        if not row or all(not c.strip() for c in row):
            continue
        where = f"{path}:{lineno}"
        if lineno == 1 and not _looks_like_time(row[0]) and not (
            len(row) > 1 and _looks_like_time(row[1])
        ):
            cols = _header_columns(row, where)
            continue
        if len(row) <= max(cols.values()):
            raise ConfigError(where, ",".join(row),
                              "a row 'timestamp,event_code,parameter' (too few columns)")
        try:
            stamp = _parse_time(row[cols["timestamp"]])
        except ValueError:
            raise ConfigError(where, row[cols["timestamp"]],
                              "a timestamp 'YYYY-MM-DD HH:MM:SS.fff' or 'MM/DD/YYYY HH:MM:SS.f'"
                              ) from None
        try:
            code, param = int(row[cols["event_code"]]), int(row[cols["parameter"]])
        except ValueError:
            raise ConfigError(where, ",".join(row), "integer event_code and parameter") from None
        if not (0 <= code <= MAX_EVENT_CODE and 0 <= param <= MAX_PARAMETER):
            raise ConfigError(where, ",".join(row),
                              f"event_code in [0, {MAX_EVENT_CODE}] and parameter in [0, {MAX_PARAMETER}]")
        if "device" in cols:
            dev = row[cols["device"]].strip()
            if device is not None and dev != str(device):
                devices.append(dev)
                continue
            if device is None and devices and dev != devices[0]:
                raise ConfigError("signal", None, f"the signal id of one controller in {path}: "
                                  f"it holds {devices[0]}, {dev}, ...")
            devices.append(dev)
        if times and stamp < times[-1]:
            raise ConfigError(where, row[cols["timestamp"]],
                              f"a timestamp >= the previous one ({times[-1]}); "
                              "events in time order")
        times.append(stamp)
        codes.append(code)
        params.append(param)
    if device is not None and "device" in cols and not times:
        raise ConfigError("signal", device, f"a signal id in {path}: "
                          + ", ".join(sorted(set(devices))[:20]))
    if not times:
        raise ConfigError(str(path), "(no events)", "at least one event row")
    start = times[0].replace(hour=0, minute=0, second=0, microsecond=0)
    t_s = np.array([(t - start).total_seconds() for t in times], dtype=float)
    dev = (str(device) if device is not None else devices[0]) if "device" in cols else ""
    return SignalLog(t_s=t_s, code=np.array(codes, dtype=int),
                     parameter=np.array(params, dtype=int), start=start, source=str(path),
                     device=int(dev) if dev.isdigit() else None)


def _looks_like_time(text: str) -> bool:
    try:
        _parse_time(text)
    except ValueError:
        return False
    return True


def _header_columns(row: list[str], where: str) -> dict[str, int]:
    cols: dict[str, int] = {}
    for i, name in enumerate(row):
        key = _HEADER_ALIASES.get(name.strip().lower().replace(" ", ""))
        if key is not None:
            cols[key] = i
    if set(cols) - {"device"} != set(HEADER):
        raise ConfigError(where, ",".join(row),
                          "a header naming timestamp, event_code and parameter (or an event row)")
    return cols

