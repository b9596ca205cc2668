"""Transports of the rig link: python-can buses opened from a ``--bus SPEC``, and a loopback stand-in.

Bus SPEC (python-can's three settings: interface, channel, bitrate, plus options)::

    INTERFACE[:CHANNEL][,key=value...]      e.g.  virtual:rig
                                                  loopback:unix:/tmp/rig.sock,role=listen
                                                  loopback:tcp:127.0.0.1:29536
                                                  socketcan:vcan0,bitrate=500000

``virtual`` is python-can's in-process bus (as :class:`FastVirtualBus`, its cheaper send);
``loopback`` is :class:`LoopbackBus`
(two processes on one machine); every other python-can interface is opened through
``can.Bus`` and imported only then. ``udp_multicast`` is refused: it sends to
multicast groups on the host's network interface.

Errors: a malformed SPEC or an unavailable interface raises
:class:`scenarios.core.parameters.ParameterError`; I/O on an open bus raises python-can's
``CanOperationError``.

Bounded in time: :class:`Port`, the view both ends use once per cycle, never waits: a frame the
transport cannot take at once is dropped and counted (``tx_dropped``, a CAN controller whose
transmit mailboxes are full), a poll reads at most ``read_limit`` frames, and frames older than
``max_age_s`` (their transport time stamp against the transport's clock) are discarded as stale.
Only the lock-step driver's :meth:`Port.sync` waits, for at most its timeout.
"""

from __future__ import annotations

import contextlib
import os
import queue
import select
import socket
import struct
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import NamedTuple

import can
from can.bus import BusABC
from can.interfaces.virtual import VirtualBus

from scenarios.core.parameters import ParameterError


class LinkUnavailable(ParameterError):
    """The link's peer cannot be reached (a loopback connect refused or timed out)."""


REFUSED_INTERFACES = {"udp_multicast": "sends to multicast groups on the host network; refused"}
LOOPBACK_HOSTS = {"127.0.0.1", "localhost", "::1"}


@dataclass(frozen=True)
class BusSpec:
    interface: str
    channel: str | None = None
    bitrate: int | None = None
    options: dict[str, str] = field(default_factory=dict)


def parse_bus_spec(text: str) -> BusSpec:
    """Parse ``INTERFACE[:CHANNEL][,key=value...]``; raises ParameterError naming the problem."""
    if not isinstance(text, str) or not text.strip():
        raise ParameterError("bus: empty SPEC (expected INTERFACE[:CHANNEL][,key=value...], e.g. virtual:rig)")
    head, *rest = text.strip().split(",")
    interface, _, channel = head.partition(":")
    interface = interface.strip()
    if not interface:
        raise ParameterError(f"bus: {text!r} has no interface")
    options: dict[str, str] = {}
    for item in rest:
        key, eq, value = item.partition("=")
        if not eq or not key.strip():
            raise ParameterError(f"bus: option {item!r} in {text!r} is not key=value")
        options[key.strip()] = value.strip()
    if "interface" in options or "channel" in options:
        raise ParameterError("bus: give interface and channel as INTERFACE:CHANNEL, not as options")
    bitrate = None
    if "bitrate" in options:
        try:
            bitrate = int(options.pop("bitrate"))
        except ValueError:
            raise ParameterError(f"bus: bitrate in {text!r} must be an integer (bit/s)") from None
        if bitrate <= 0:
            raise ParameterError(f"bus: bitrate must be positive, got {bitrate}")
    return BusSpec(interface, channel or None, bitrate, options)


def open_bus(spec: BusSpec | str, **overrides) -> BusABC:
    """Open the bus of ``spec``; the backend is imported here, not at module import."""
    if isinstance(spec, str):
        spec = parse_bus_spec(spec)
    options = {**spec.options, **overrides}
    if spec.interface in REFUSED_INTERFACES:
        raise ParameterError(f"bus: interface {spec.interface!r} {REFUSED_INTERFACES[spec.interface]}")
    if spec.interface == "loopback":
        if spec.channel is None:
            raise ParameterError("bus: loopback needs a channel, unix:PATH or tcp:127.0.0.1:PORT")
        return LoopbackBus(spec.channel, bitrate=spec.bitrate, **options)
    if spec.interface == "virtual":
        try:
            return FastVirtualBus(channel=spec.channel or "rig", **options)
        except (can.CanInitializationError, TypeError, ValueError) as exc:
            raise ParameterError(f"bus: cannot open virtual:{spec.channel}: {exc}") from None
    from can.interfaces import VALID_INTERFACES

    if spec.interface not in VALID_INTERFACES:
        raise ParameterError(
            f"bus: unknown interface {spec.interface!r} (loopback, virtual or a python-can interface)"
        )
    kwargs = dict(options)
    if spec.bitrate is not None:
        kwargs["bitrate"] = spec.bitrate
    try:
        return can.Bus(interface=spec.interface, channel=spec.channel or "rig", **kwargs)
    except (can.CanInterfaceNotImplementedError, can.CanInitializationError, OSError, ValueError) as exc:
        raise ParameterError(f"bus: cannot open {spec.interface}:{spec.channel}: {exc}") from None


class _FrameFlags(NamedTuple):
    """The flags of a CAN frame, as python-can's ``Message`` names them."""

    is_extended_id: bool
    is_remote_frame: bool
    is_error_frame: bool
    is_fd: bool
    bitrate_switch: bool
    error_state_indicator: bool


#: an 11-bit-identifier classic CAN data frame (what the rig link sends)
_CLASSIC_DATA_FRAME = _FrameFlags(False, False, False, False, False, False)


class FastVirtualBus(VirtualBus):
    """python-can's ``virtual`` bus with a cheaper send and poll; channels, queues and ordering are python-can's.

    python-can deep-copies the frame for each receiver (``copy.deepcopy`` of its bytearray through the
    copy module, about 10 us per frame); this builds the same copy field by field (data in a new
    bytearray) in about 1 us, and :meth:`send_frame` builds it from the identifier and data without a
    sender's message (what :class:`Port` sends). A poll (``recv`` with a zero timeout) on a bus without
    filters takes the next frame straight from the queue (no time-out loop, no receive log record) and
    returns None at once when it is empty. Buses of both classes on one channel receive each other's
    frames. Opened directly, not through ``can.Bus``: python-can's configuration files and ``CAN_*``
    variables do not apply.
    """

    def send(self, msg: can.Message, timeout: float | None = None) -> None:
        flags = _FrameFlags(msg.is_extended_id, msg.is_remote_frame, msg.is_error_frame, msg.is_fd,
                            msg.bitrate_switch, msg.error_state_indicator)
        self._deliver(msg.arbitration_id, msg.data, msg.timestamp, msg.dlc, flags, timeout)

    def send_frame(self, arbitration_id: int, data: bytes, timestamp: float = 0.0) -> None:
        """``send(can.Message(arbitration_id=..., data=data, is_extended_id=False, timestamp=...))``.

        Without building that message."""
        self._deliver(arbitration_id, data, timestamp, len(data), _CLASSIC_DATA_FRAME, None)

    def _deliver(self, arbitration_id, data, timestamp, dlc, flags: _FrameFlags, timeout) -> None:
        """A copy of the frame into every other queue on the channel (and our own with receive_own_messages)."""
        self._check_if_open()
        if not self.preserve_timestamps:
            timestamp = time.time()
        is_extended_id, is_remote_frame, is_error_frame, is_fd, bitrate_switch, error_state_indicator = flags
        all_sent = True
        for bus_queue in self.channel:
            if bus_queue is self.queue and not self.receive_own_messages:
                continue
            copy = can.Message(
                timestamp=timestamp, arbitration_id=arbitration_id, is_extended_id=is_extended_id,
                is_remote_frame=is_remote_frame, is_error_frame=is_error_frame, channel=self.channel_id,
                dlc=dlc, data=bytearray(data), is_fd=is_fd, is_rx=bus_queue is not self.queue,
                bitrate_switch=bitrate_switch, error_state_indicator=error_state_indicator,
            )
            try:
                bus_queue.put(copy, block=True, timeout=timeout)
            except queue.Full:
                all_sent = False
        if not all_sent:
            raise can.CanOperationError("Could not send message to one or more recipients")

    def recv(self, timeout: float | None = None) -> can.Message | None:
        if timeout == 0.0 and self._filters is None:
            self._check_if_open()
            if not self.queue.qsize():
                return None
            try:
                return self.queue.get_nowait()
            except queue.Empty:
                return None
        return super().recv(timeout)


# --- loopback stand-in ---------------------------------------------------------------------------

_RECORD = struct.Struct("<IBBxxd64s")  # id, flags, dlc, pad, timestamp, data
_F_EXTENDED, _F_FD, _F_REMOTE, _F_ERROR = 1, 2, 4, 8


def _pack(msg: can.Message, timestamp: float) -> bytes:
    flags = (
        (_F_EXTENDED if msg.is_extended_id else 0)
        | (_F_FD if msg.is_fd else 0)
        | (_F_REMOTE if msg.is_remote_frame else 0)
        | (_F_ERROR if msg.is_error_frame else 0)
    )
    return _RECORD.pack(msg.arbitration_id, flags, msg.dlc, timestamp, bytes(msg.data))


def _unpack(record: bytes, channel: str) -> can.Message:
    arb, flags, dlc, stamp, data = _RECORD.unpack(record)
    return can.Message(
        timestamp=stamp,
        arbitration_id=arb,
        is_extended_id=bool(flags & _F_EXTENDED),
        is_fd=bool(flags & _F_FD),
        is_remote_frame=bool(flags & _F_REMOTE),
        is_error_frame=bool(flags & _F_ERROR),
        dlc=dlc,
        data=data[:dlc] if not flags & _F_REMOTE else None,
        channel=channel,
        is_rx=True,
    )


def _parse_endpoint(channel: str) -> tuple[int, object]:
    kind, _, rest = channel.partition(":")
    if kind == "unix" and rest:
        return socket.AF_UNIX, rest
    if kind == "tcp":
        host, _, port = rest.rpartition(":")
        host = host.strip("[]")
        if host not in LOOPBACK_HOSTS:
            raise ParameterError(f"bus: loopback host must be 127.0.0.1 or ::1, got {host!r} (never the network)")
        try:
            port_number = int(port)
        except ValueError:
            raise ParameterError(f"bus: loopback port {port!r} is not an integer") from None
        family = socket.AF_INET6 if host == "::1" else socket.AF_INET
        return family, ("127.0.0.1" if host == "localhost" else host, port_number)
    raise ParameterError(f"bus: loopback channel {channel!r} must be unix:PATH or tcp:127.0.0.1:PORT")


class LoopbackBus(BusABC):
    """A point-to-point CAN stand-in over a Unix socket or TCP on 127.0.0.1.

    One side listens (``role=listen``), the other connects (``role=connect``); frames sent
    on one side are received, in order and unmodified, on the other. Frames sent while no
    peer is connected are discarded and counted in :attr:`dropped_unconnected`.

    Time stamps: a received frame's ``timestamp`` is the moment it entered the link, the sender's
    ``time.monotonic()`` at :meth:`send` (CLOCK_MONOTONIC, one clock for every process of the
    machine: both ends are on it); :attr:`timestamp_clock` is that clock, against which a receiver
    tells a frame's age. The sender's ``msg.timestamp`` is not carried.

    Never blocking: :meth:`send` waits at most ``timeout`` (None or 0: not at all) for room in the
    socket buffer, else raises ``CanOperationError`` (the frame is dropped); a record the socket took
    only in part is completed before the next frame. A receive reads at most 64 records per call.

    What it does not model: arbitration and priorities (frames arrive in send order; a
    high-priority flood never starves other frames by itself), bit timing and bus load
    (``bitrate`` is recorded, not enforced; there is no transmission delay beyond the
    socket's), ACK, error frames and error counters, bus-off, more than two nodes, and
    acceptance filtering in hardware (python-can's software filters apply).
    """

    def __init__(
        self,
        channel: str,
        role: str = "connect",
        bitrate: int | None = None,
        connect_timeout_s: float | str = 5.0,
        can_filters=None,
        **kwargs,
    ) -> None:
        if role not in ("listen", "connect"):
            raise ParameterError(f"bus: loopback role must be listen or connect, got {role!r}")
        self.role = role
        self.bitrate = bitrate
        self._family, self._address = _parse_endpoint(channel)
        self.channel_info = f"loopback {channel} ({role})"
        self._channel = channel
        self._server: socket.socket | None = None
        self._sock: socket.socket | None = None
        self._buffer = bytearray()
        self._tx_tail = b""  # the rest of a record the socket took only in part
        self._rx: deque[can.Message] = deque()
        self.dropped_unconnected = 0
        try:
            if role == "listen":
                self._listen()
            else:
                self._connect(float(connect_timeout_s))
        except OSError as exc:
            error = LinkUnavailable if role == "connect" else ParameterError
            raise error(f"bus: loopback {channel} ({role}): {exc.strerror or exc}") from None
        super().__init__(channel=channel, can_filters=can_filters, **kwargs)

    @property
    def address(self):
        """The bound address (the actual port when listening on TCP port 0)."""
        sock = self._server or self._sock
        return sock.getsockname() if self.role == "listen" else self._address

    def _listen(self) -> None:
        server = socket.socket(self._family, socket.SOCK_STREAM)
        if self._family == socket.AF_UNIX:
            path = Path(self._address)
            if path.exists() and path.is_socket():
                path.unlink()
        else:
            server.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        server.bind(self._address)
        server.listen(1)
        server.setblocking(False)
        self._server = server

    def _connect(self, timeout_s: float) -> None:
        sock = socket.socket(self._family, socket.SOCK_STREAM)
        sock.settimeout(timeout_s)
        sock.connect(self._address)
        self._adopt(sock)

    def _adopt(self, sock: socket.socket) -> None:
        if sock.family != socket.AF_UNIX:
            sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        sock.setblocking(False)
        self._sock = sock
        self._buffer.clear()
        self._tx_tail = b""

    def _accept(self, timeout: float | None) -> bool:
        if self._sock is not None:
            return True
        if self._server is None:
            return False
        ready, _, _ = select.select([self._server], [], [], timeout)
        if not ready:
            return False
        sock, _ = self._server.accept()
        self._adopt(sock)
        return True

    @property
    def connected(self) -> bool:
        return self._accept(0.0)

    def _drop_peer(self) -> None:
        if self._sock is not None:
            self._sock.close()
        self._sock = None
        self._buffer.clear()
        self._tx_tail = b""

    timestamp_clock = staticmethod(time.monotonic)

    def _put(self, data: bytes, deadline: float) -> int:
        """Send what the socket takes of ``data`` by ``deadline`` (monotonic; one wait at most); bytes taken."""
        try:
            return self._sock.send(data)
        except BlockingIOError:
            pass
        wait = deadline - time.monotonic()
        if wait <= 0.0:
            return 0
        _, writable, _ = select.select([], [self._sock], [], wait)
        if not writable:
            return 0
        try:
            return self._sock.send(data)
        except BlockingIOError:
            return 0

    def send(self, msg: can.Message, timeout: float | None = None) -> None:
        """Send ``msg``, waiting at most ``timeout`` [s] (None or 0: no wait); CanOperationError if it cannot go."""
        if not self._accept(0.0):
            self.dropped_unconnected += 1
            return
        deadline = time.monotonic() + (timeout or 0.0)
        try:
            if self._tx_tail:
                self._tx_tail = self._tx_tail[self._put(self._tx_tail, deadline):]
                if self._tx_tail:
                    raise can.CanOperationError("loopback: send buffer full (frame dropped)")
            record = _pack(msg, time.monotonic())
            sent = self._put(record, deadline)
        except (BrokenPipeError, ConnectionResetError):
            self._drop_peer()
            self.dropped_unconnected += 1
            return
        if sent == 0:
            raise can.CanOperationError("loopback: send buffer full (frame dropped)")
        self._tx_tail = record[sent:]

    #: bytes read per receive call at most (64 records)
    _READ_BYTES = 64 * _RECORD.size

    def _fill(self, timeout: float | None) -> None:
        if not self._accept(timeout):
            return
        ready, _, _ = select.select([self._sock], [], [], timeout)
        if not ready:
            return
        try:
            chunk = self._sock.recv(self._READ_BYTES)
        except BlockingIOError:
            chunk = None
        except ConnectionResetError:
            chunk = b""
        if chunk == b"":
            self._drop_peer()
            return
        if chunk:
            self._buffer += chunk
        size = _RECORD.size
        n = len(self._buffer) // size
        for i in range(n):
            self._rx.append(_unpack(bytes(self._buffer[i * size : (i + 1) * size]), self._channel))
        del self._buffer[: n * size]

    def _recv_internal(self, timeout: float | None):
        if not self._rx:
            self._fill(timeout)
        if self._rx:
            return self._rx.popleft(), False
        return None, False

    def fileno(self) -> int:
        sock = self._sock or self._server
        return sock.fileno() if sock is not None else -1

    def shutdown(self) -> None:
        super().shutdown()
        self._drop_peer()
        if self._server is not None:
            self._server.close()
            self._server = None
            if self._family == socket.AF_UNIX and self.role == "listen":
                with contextlib.suppress(OSError):
                    os.unlink(self._address)


# --- port: the tick-oriented view both ends use -----------------------------------------------


class Port:
    """A bus seen once per cycle: send frames, poll what arrived (bounded per cycle); nothing here waits.

    :meth:`send` hands a frame to the transport without waiting; one it cannot take now is dropped
    and counted in ``tx_dropped`` (not in ``tx_frames``). :meth:`poll` reads at most ``read_limit``
    frames (default 4 x the budget), discards those older than ``max_age_s`` (``stale``; None: no age
    check, as in lock-step, where time stamps are not clock times), keeps the first ``budget`` of the
    rest and counts the others as ``overflow`` (a CAN controller's receive FIFO overrunning between two
    services); frames beyond the read limit stay in the transport for the next poll. A frame's age is
    ``clock() - msg.timestamp``, ``clock`` the transport's (:attr:`LoopbackBus.timestamp_clock`;
    ``time.time`` for the others, python-can's convention: the virtual bus stamps at send, socketcan
    with the kernel's receive time). :meth:`sync` blocks until a given number of frames have arrived:
    used only by the lock-step simulated-time driver, so that a socket transport delivers
    deterministically.
    """

    def __init__(self, bus: BusABC, *, read_limit: int | None = None, max_age_s: float | None = None,
                 clock: Callable[[], float] | None = None) -> None:
        self.bus = bus
        self.read_limit = read_limit
        self.max_age_s = max_age_s
        self.clock = clock if clock is not None else getattr(bus, "timestamp_clock", time.time)
        self.tx_frames = 0
        self.tx_dropped = 0
        self.rx_frames = 0
        self.overflow = 0
        self.stale = 0
        self._pending: deque[can.Message] = deque()
        self._send_frame = getattr(bus, "send_frame", None)  # FastVirtualBus: no sender's message to build

    def send(self, arbitration_id: int, data: bytes, timestamp: float = 0.0) -> bool:
        """Hand one frame to the transport without waiting; False if it was dropped (transport full or closed)."""
        try:
            if self._send_frame is not None:
                self._send_frame(arbitration_id, data, timestamp)
            else:
                self.bus.send(can.Message(arbitration_id=arbitration_id, data=data, is_extended_id=False,
                                          timestamp=timestamp), timeout=0.0)
        except can.CanOperationError:
            self.tx_dropped += 1
            return False
        self.tx_frames += 1
        return True

    def _drain(self, timeout: float) -> bool:
        msg = self.bus.recv(timeout=timeout)
        if msg is None:
            return False
        self._pending.append(msg)
        self.rx_frames += 1
        return True

    def sync(self, expected_rx_total: int, timeout_s: float = 2.0) -> None:
        """Block until ``expected_rx_total`` frames have been received in all (lock-step only; each wait bounded)."""
        while self.rx_frames < expected_rx_total:
            if not self._drain(timeout_s):
                raise can.CanOperationError(
                    f"lock-step: {self.rx_frames} of {expected_rx_total} frames arrived within {timeout_s} s"
                )

    def poll(self, budget: int) -> list[can.Message]:
        """Frames received since the last poll: at most ``budget``, none stale; see the class docstring."""
        limit = self.read_limit if self.read_limit is not None else 4 * budget
        pending = self._pending
        while len(pending) < limit and self._drain(0.0):
            pass
        max_age = self.max_age_s
        now = self.clock() if max_age is not None else 0.0
        out = []
        for _ in range(min(limit, len(pending))):
            msg = pending.popleft()
            if max_age is not None and now - msg.timestamp > max_age:
                self.stale += 1
            elif len(out) < budget:
                out.append(msg)
            else:
                self.overflow += 1
        return out

    def close(self) -> None:
        self.bus.shutdown()
