"""Faults injected on the wire of a SIL trip: what ``ecoacc sil --fault SPEC`` accepts.

A fault is one of

``kill:NODE@T``
    the launcher kills NODE (``planner`` or ``acc``) with SIGKILL at T
    seconds of simulation time after the trip's start;
``restart:NODE@T``
    the launcher kills NODE at T and starts a new one at once (it rejoins from the current state);
``delay:TOPIC=D``
    every message of TOPIC (``spat``, ``radar``, ``reference``) reaches the bus D later, in
    simulation time (``150ms`` or ``0.15s``): the publisher holds it back D / time-scale of wall
    time, so the effect does not depend on the time scale;
``drop:TOPIC=P%``
    each message of TOPIC (``spat``, ``radar``, ``reference``, or ``can``: the ACC's command
    frames) is lost with probability P, drawn from the trip's seed;
``bus-off@T``
    the ACC's CAN controller goes bus-off at T and stays off (production ACCs do not re-engage
    without the driver).

``@T`` may be left out of ``kill``, ``restart`` and ``bus-off``: T is then
:data:`DEFAULT_AT_S`. A bad spec is a :class:`~ecoacc.errors.ConfigError` naming it and the
forms allowed.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from ecoacc.errors import ConfigError

# the vehicle interface is the safety element the faults are checked against: not killed (were it
# gone, the plant's actuators brake blind after a few steps: ecoacc.sil.nodes.PLANT_TIMEOUT_STEPS)
KILLABLE_NODES = ("planner", "acc")
DELAY_TOPICS = ("spat", "radar", "reference")
DROP_TOPICS = ("spat", "radar", "reference", "can")
FAULT_KINDS = ("kill", "restart", "delay", "drop", "bus-off")
DEFAULT_AT_S = 30.0  # [s] of simulation time after the start, when a timed fault gives no @T
MAX_DELAY_S = 10.0  # [s] a longer delay is a lost topic: use drop
FORMS = ("kill:NODE@T", "restart:NODE@T", "delay:TOPIC=150ms", "drop:TOPIC=30%", "bus-off@T")

_TIMED = re.compile(r"^(kill|restart):([a-z-]+)(?:@([0-9.]+)s?)?$")
_BUS_OFF = re.compile(r"^bus-off(?:@([0-9.]+)s?)?$")
_DELAY = re.compile(r"^delay:([a-z]+)=([0-9.]+)(ms|s)$")
_DROP = re.compile(r"^drop:([a-z]+)=([0-9.]+)%$")


@dataclass(frozen=True)
class Fault:
    """One parsed fault: ``kind`` (one of :data:`FAULT_KINDS`), its node or topic, when, how much."""

    kind: str
    target: str = ""  # the node (kill, restart), the topic (delay, drop), "acc" (bus-off)
    at_s: float | None = None  # [s] after the trip's start (kill, restart, bus-off)
    delay_s: float = 0.0  # [s] of simulation time (delay)
    probability: float = 0.0  # [0, 1] (drop)
    spec: str = ""  # as given

    def to_dict(self) -> dict:
        return {"spec": self.spec, "kind": self.kind, "target": self.target, "at_s": self.at_s,
                "delay_s": self.delay_s if self.kind == "delay" else None,
                "probability": self.probability if self.kind == "drop" else None}


def _number(spec: str, text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise ConfigError("--fault", spec, f"a number where {text!r} stands; forms: " + ", ".join(FORMS)) from None


def parse_fault(spec: str) -> Fault:
    """The fault of one ``--fault`` value (module docstring)."""
    raw = spec
    spec = spec.strip().lower()
    if m := _TIMED.match(spec):
        kind, node, at = m.group(1), m.group(2), m.group(3)
        if node not in KILLABLE_NODES:
            raise ConfigError("--fault", raw, f"{kind}: a node among " + ", ".join(KILLABLE_NODES)
                              + " (traffic is the simulation itself)")
        return Fault(kind, node, _number(raw, at) if at else DEFAULT_AT_S, spec=raw)
    if m := _BUS_OFF.match(spec):
        return Fault("bus-off", "acc", _number(raw, m.group(1)) if m.group(1) else DEFAULT_AT_S, spec=raw)
    if m := _DELAY.match(spec):
        topic = m.group(1)
        if topic not in DELAY_TOPICS:
            raise ConfigError("--fault", raw, "delay: a topic among " + ", ".join(DELAY_TOPICS))
        d = _number(raw, m.group(2)) * (1e-3 if m.group(3) == "ms" else 1.0)
        if not 0.0 < d <= MAX_DELAY_S:
            raise ConfigError("--fault", raw, f"a delay in (0, {MAX_DELAY_S:g}] s")
        return Fault("delay", topic, delay_s=d, spec=raw)
    if m := _DROP.match(spec):
        topic = m.group(1)
        if topic not in DROP_TOPICS:
            raise ConfigError("--fault", raw, "drop: a topic among " + ", ".join(DROP_TOPICS))
        p = _number(raw, m.group(2))
        if not 0.0 < p <= 100.0:
            raise ConfigError("--fault", raw, "a loss in (0, 100] %")
        return Fault("drop", topic, probability=p / 100.0, spec=raw)
    raise ConfigError("--fault", raw, "one of the forms " + ", ".join(FORMS))


def parse_faults(specs: list[str] | tuple[str, ...]) -> tuple[Fault, ...]:
    """Every ``--fault`` value parsed; one topic is delayed or dropped at most once, a node
    killed or restarted at most once."""
    faults = tuple(parse_fault(s) for s in specs)
    seen: dict[tuple[str, str], str] = {}
    for f in faults:
        key = ("node" if f.kind in ("kill", "restart", "bus-off") else f.kind, f.target)
        if key in seen:
            raise ConfigError("--fault", f.spec, f"one fault per {'node' if key[0] == 'node' else 'topic'}; "
                              f"{seen[key]!r} already names {f.target}")
        seen[key] = f.spec
    return faults
