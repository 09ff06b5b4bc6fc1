"""The live run's addresses: UDP sockets on the loopback network 127.0.0.0/8, never anything else.

:func:`loopback` refuses any address outside 127.0.0.0/8 (a live run never reaches another machine);
:func:`bind_all` binds one datagram socket per robot, on ``port_base + i``, or on ports the system
picks when ``port_base`` is 0, so that concurrent runs never collide.
"""

from __future__ import annotations

import ipaddress
import socket

from ..errors import UserError

DEFAULT_ADDRESS = "127.0.0.1"
LOOPBACK = ipaddress.ip_network("127.0.0.0/8")


def loopback(address: str) -> str:
    """``address`` when it is an IPv4 address in 127.0.0.0/8; UserError otherwise."""
    try:
        ip = ipaddress.ip_address(address)
    except ValueError:
        raise UserError(f"{address!r} is not an IP address; live mode runs on 127.0.0.0/8 only", source="--address") from None
    if ip.version != 4 or ip not in LOOPBACK:
        raise UserError(f"{address} is not a loopback address; live mode runs on 127.0.0.0/8 only", source="--address")
    return str(ip)


def bind(address: str, port: int) -> socket.socket:
    """A datagram socket bound to (``address``, ``port``), with a receive buffer for bursts."""
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 20)
        sock.bind((loopback(address), port))
    except OSError as exc:
        sock.close()
        raise UserError(f"cannot bind UDP {address}:{port}: {exc.strerror or exc}", source="--port-base") from None
    return sock


def bind_all(address: str, n_robots: int, port_base: int) -> list[socket.socket]:
    """One bound socket per robot: ports ``port_base + i``, or system-chosen ones when ``port_base`` is 0."""
    if port_base and not 1024 <= port_base <= 65535 - n_robots:
        raise UserError(f"port base {port_base} leaves no room for {n_robots} robots in 1024-65535", source="--port-base")
    socks: list[socket.socket] = []
    try:
        for i in range(n_robots):
            socks.append(bind(address, port_base + i if port_base else 0))
    except UserError:
        for s in socks:
            s.close()
        raise
    return socks
