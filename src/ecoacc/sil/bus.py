"""The middleware: an Eclipse Zenoh session on localhost with per-topic counters and latency.

Each process opens one :class:`SilBus`, with multicast scouting off (explicit TCP endpoints
only, ``tcp/127.0.0.1:PORT``), so it works where multicast does not and two runs on one machine
never see each other. The hub (the launcher) is a Zenoh *router* listening on a free port
(:meth:`SilBus.listen_local`); every node is a *client* connected to it
(:meth:`SilBus.connect_to`), and the router carries each message from its publisher to every
subscriber (Zenoh peers do not route for each other). Publications are reliable with ``BLOCK`` congestion control:
Zenoh keeps the order of one publisher's messages and does not drop them under load; a gap in a
subscriber's ``seq`` is therefore a real loss (or a fault injected on the wire).

Per topic a subscriber counts

``received``
    messages decoded and handed to the callback;
``dropped``
    messages missing from the sequence: a jump from ``seq`` k to k + 1 + n counts n;
``stale``
    messages whose ``seq`` is not above the last one of the same publishing session (repeated
    or out of order; not delivered);
``restarts``
    messages from a new publishing session (each publication carries its session's Zenoh id as
    the attachment): the node started again, its sequence from 0; delivered, and counted from
    there (what was lost between the two lives is not known: not counted as dropped);
``malformed``
    payloads that are not a valid message of the expected type and version (:class:`WireError`;
    not delivered);

and the transport latency ``time.time_ns() - wall_ns`` at reception (one clock on one machine).
"""

from __future__ import annotations

import json
import socket
import threading
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from ecoacc.errors import ConfigError, SimulatorError
from ecoacc.sil.messages import Message, WireError, topic_key

LOCALHOST = "127.0.0.1"
LATENCY_WINDOW = 10_000  # latencies kept per topic for the percentiles (the latest ones)
ZENOH_MODES = ("router", "client", "peer")
PORT_TRIES = 8  # a probed free port may be taken before Zenoh binds it: try again


def _zenoh() -> Any:
    try:
        import zenoh
    except ImportError as e:  # pragma: no cover - the sil extra is installed in the test environment
        raise SimulatorError("the SIL middleware needs Eclipse Zenoh: pip install 'ecoacc[sil]'") from e
    return zenoh


def free_tcp_port(host: str = LOCALHOST) -> int:
    """A TCP port on ``host`` that nothing listens on now (the OS's choice for port 0)."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind((host, 0))
        return int(s.getsockname()[1])


@dataclass(frozen=True)
class BusConfig:
    """Where a node's Zenoh session listens and whom it connects to.

    Attributes
    ----------
    listen : tuple of str
        Zenoh endpoints this session accepts connections on, e.g. ``("tcp/127.0.0.1:7447",)``.
    connect : tuple of str
        Endpoints of the sessions to connect to.
    mode : str
        Zenoh's session mode: ``router`` (the hub: it routes between the sessions connected to
        it), ``client`` (a node: connects to the hub only) or ``peer``.
    """

    listen: tuple[str, ...] = ()
    connect: tuple[str, ...] = ()
    mode: str = "peer"

    def __post_init__(self) -> None:
        for name in ("listen", "connect"):
            for ep in getattr(self, name):
                if not isinstance(ep, str) or not ep.startswith(("tcp/", "udp/", "unixsock-stream/")):
                    raise ConfigError(f"bus.{name}", ep, "a Zenoh endpoint like 'tcp/127.0.0.1:7447'")
        if self.mode not in ZENOH_MODES:
            raise ConfigError("bus.mode", self.mode, "one of " + ", ".join(ZENOH_MODES))
        if not self.listen and not self.connect:
            raise ConfigError("bus", "no endpoints", "at least one listen or connect endpoint")

    def zenoh_config(self) -> Any:
        zenoh = _zenoh()
        c = zenoh.Config()
        c.insert_json5("mode", json.dumps(self.mode))
        c.insert_json5("scouting/multicast/enabled", "false")
        c.insert_json5("listen/endpoints", json.dumps(list(self.listen)))
        c.insert_json5("connect/endpoints", json.dumps(list(self.connect)))
        return c


@dataclass(frozen=True)
class LatencyStats:
    """Transport latency of one topic over its last ``LATENCY_WINDOW`` messages [s]."""

    count: int
    mean_s: float
    p50_s: float
    p99_s: float
    max_s: float


@dataclass(frozen=True)
class TopicStats:
    """A snapshot of one topic's counters (see the module docstring)."""

    key: str
    received: int
    dropped: int
    stale: int
    restarts: int
    malformed: int
    callback_errors: int
    last_seq: int | None
    latency: LatencyStats | None


class _Counters:
    def __init__(self, key: str) -> None:
        self.key = key
        self.received = self.dropped = self.stale = self.restarts = self.malformed = self.callback_errors = 0
        self.last_seq: int | None = None
        self.last_life: bytes | None = None  # the publishing session of last_seq
        self.latency_ns: deque[int] = deque(maxlen=LATENCY_WINDOW)
        self.last_error = ""

    def snapshot(self) -> TopicStats:
        lat = None
        if self.latency_ns:
            xs = sorted(self.latency_ns)
            n = len(xs)
            lat = LatencyStats(count=n, mean_s=sum(xs) / n * 1e-9, p50_s=xs[n // 2] * 1e-9,
                               p99_s=xs[min(n - 1, int(0.99 * n))] * 1e-9, max_s=xs[-1] * 1e-9)
        return TopicStats(key=self.key, received=self.received, dropped=self.dropped, stale=self.stale,
                          restarts=self.restarts, malformed=self.malformed, callback_errors=self.callback_errors,
                          last_seq=self.last_seq, latency=lat)


class SilBus:
    """One node's Zenoh session: publish and subscribe ecoacc messages, count what arrives.

    Parameters
    ----------
    config : BusConfig
        The endpoints; see :meth:`listen_local` for a session on a free local port.

    Notes
    -----
    Callbacks run on Zenoh's threads: keep them short (hand the message to a queue). An exception
    in a callback is counted (``callback_errors``) and does not stop the subscription.
    """

    def __init__(self, config: BusConfig) -> None:
        zenoh = _zenoh()
        self.config = config
        try:
            self._session = zenoh.open(config.zenoh_config())
        except zenoh.ZError as e:
            raise SimulatorError(f"cannot open the Zenoh session ({config}): {e}") from None
        self._lock = threading.Lock()
        self._publishers: dict[str, Any] = {}
        self._subscribers: list[Any] = []
        self._counters: dict[str, _Counters] = {}
        self._closed = False
        self._life = str(self._session.zid()).encode()  # attached to each publication (restarts)

    @classmethod
    def listen_local(cls, host: str = LOCALHOST) -> SilBus:
        """The hub: a router listening on a free TCP port of ``host`` (its :attr:`endpoint`);
        it carries every message between the sessions connected to it."""
        last: Exception | None = None
        for _ in range(PORT_TRIES):
            try:
                return cls(BusConfig(listen=(f"tcp/{host}:{free_tcp_port(host)}",), mode="router"))
            except SimulatorError as e:  # the port was taken between the probe and the bind
                last = e
        raise SimulatorError(f"no free TCP port on {host} after {PORT_TRIES} tries: {last}")

    @classmethod
    def connect_to(cls, *endpoints: str) -> SilBus:
        """A node: a client session connected to the hub's endpoint (listening on none)."""
        return cls(BusConfig(connect=tuple(endpoints), mode="client"))

    @property
    def endpoint(self) -> str:
        """The first endpoint this session listens on (what the others connect to)."""
        if not self.config.listen:
            raise ConfigError("bus.listen", (), "a listening session (SilBus.listen_local)")
        return self.config.listen[0]

    # -- publishing ------------------------------------------------------------------------------
    def _publisher(self, key: str, remote_only: bool = False) -> Any:
        pub = self._publishers.get((key, remote_only))
        if pub is None:
            zenoh = _zenoh()
            pub = self._session.declare_publisher(
                key, reliability=zenoh.Reliability.RELIABLE, congestion_control=zenoh.CongestionControl.BLOCK,
                allowed_destination=zenoh.Locality.REMOTE if remote_only else zenoh.Locality.ANY)
            self._publishers[(key, remote_only)] = pub
        return pub

    def publish(self, topic: str, msg: Message) -> None:
        """Publish ``msg`` (its JSON bytes) on ``ecoacc/<topic>``."""
        self.publish_bytes(topic, msg.to_bytes())

    def publish_bytes(self, topic: str, payload: bytes, *, remote_only: bool = False) -> None:
        """Publish raw bytes on ``ecoacc/<topic>`` (the CAN gateway's frames).

        ``remote_only``: to other sessions only (not to this session's own subscribers).
        """
        self._check_open()
        self._publisher(topic_key(topic), remote_only).put(payload, attachment=self._life)

    def has_subscribers(self, topic: str) -> bool:
        """Another session subscribes to ``ecoacc/<topic>`` (Zenoh's matching status)."""
        self._check_open()
        return bool(self._publisher(topic_key(topic), True).matching_status.matching)

    def wait_for_subscribers(self, topic: str, timeout_s: float) -> bool:
        """Wait until another session's subscriber of ``topic`` is known (True) or ``timeout_s``
        passed (False)."""
        return _wait(lambda: self.has_subscribers(topic), timeout_s)

    # -- subscribing -----------------------------------------------------------------------------
    def subscribe(self, topic: str, message_type: type[Message], callback: Callable[[Message], None], *,
                  remote_only: bool = False) -> None:
        """Call ``callback(msg)`` for each valid message of ``message_type`` on ``ecoacc/<topic>``.

        Counted per topic (:meth:`stats`): received, dropped (seq gaps), stale, restarts, malformed,
        latency.
        ``remote_only``: ignore what this session publishes itself.
        """
        key = topic_key(topic)
        counters = self._counter(key)

        def on_sample(sample: Any) -> None:
            now_ns = time.time_ns()
            try:
                msg = message_type.from_bytes(sample.payload.to_bytes())
            except WireError as e:
                with self._lock:
                    counters.malformed += 1
                    counters.last_error = str(e)
                return
            with self._lock:
                last = counters.last_seq
                life = b"" if sample.attachment is None else sample.attachment.to_bytes()
                if last is not None and life != counters.last_life:
                    counters.restarts += 1  # a new life of the publisher: its sequence again from 0
                elif last is not None and msg.seq <= last:
                    counters.stale += 1
                    return
                elif last is not None:
                    counters.dropped += msg.seq - last - 1
                counters.last_seq, counters.last_life = msg.seq, life
                counters.received += 1
                counters.latency_ns.append(now_ns - msg.wall_ns)
            self._call(counters, callback, msg)

        self._declare(key, on_sample, remote_only)

    def subscribe_bytes(self, topic: str, callback: Callable[[bytes], None], *, remote_only: bool = False) -> None:
        """Call ``callback(payload)`` for each publication on ``ecoacc/<topic>``.

        Counted as received, or as malformed where the callback raises :class:`WireError` (the
        CAN gateway's frames).
        """
        key = topic_key(topic)
        counters = self._counter(key)

        def on_sample(sample: Any) -> None:
            self._call(counters, callback, sample.payload.to_bytes(), count_received=True)

        self._declare(key, on_sample, remote_only)

    def _call(self, counters: _Counters, callback: Callable[[Any], None], arg: Any, *,
              count_received: bool = False) -> None:
        try:
            callback(arg)
        except WireError as e:
            with self._lock:
                counters.malformed += 1
                counters.last_error = str(e)
            return
        except Exception as e:  # noqa: BLE001 - a node's bug must not kill Zenoh's thread
            with self._lock:
                counters.callback_errors += 1
                counters.last_error = f"callback: {type(e).__name__}: {e}"
            return
        if count_received:
            with self._lock:
                counters.received += 1

    def _declare(self, key: str, on_sample: Callable[[Any], None], remote_only: bool) -> None:
        self._check_open()
        zenoh = _zenoh()
        origin = zenoh.Locality.REMOTE if remote_only else zenoh.Locality.ANY
        sub = self._session.declare_subscriber(key, on_sample, allowed_origin=origin)
        self._subscribers.append(sub)

    def _counter(self, key: str) -> _Counters:
        with self._lock:
            return self._counters.setdefault(key, _Counters(key))

    def stats(self, topic: str) -> TopicStats:
        """The counters of ``ecoacc/<topic>`` now."""
        key = topic_key(topic)
        with self._lock:
            c = self._counters.get(key)
            return c.snapshot() if c is not None else _Counters(key).snapshot()

    def last_error(self, topic: str) -> str:
        """Why the last malformed payload or failed callback of ``topic`` was refused."""
        with self._lock:
            c = self._counters.get(topic_key(topic))
            return "" if c is None else c.last_error

    # -- peers and lifetime ----------------------------------------------------------------------
    def peer_count(self) -> int:
        return len(list(self._session.info.peers_zid()))

    def wait_for_peers(self, n: int, timeout_s: float) -> bool:
        """Wait until ``n`` peers are connected (True) or ``timeout_s`` passed (False)."""
        return _wait(lambda: self.peer_count() >= n, timeout_s)

    def _check_open(self) -> None:
        if self._closed:
            raise SimulatorError("the SIL bus is closed")

    def close(self) -> None:
        """Undeclare everything and close the session (idempotent)."""
        if self._closed:
            return
        self._closed = True
        for sub in self._subscribers:
            sub.undeclare()
        for pub in self._publishers.values():
            pub.undeclare()
        self._session.close()

    def __enter__(self) -> SilBus:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _wait(predicate: Callable[[], bool], timeout_s: float, poll_s: float = 0.005) -> bool:
    deadline = time.monotonic() + timeout_s
    while True:
        if predicate():
            return True
        if time.monotonic() >= deadline:
            return False
        time.sleep(poll_s)
