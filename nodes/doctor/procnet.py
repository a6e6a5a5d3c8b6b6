"""Which IPv4/IPv6 sockets a process holds, from ``/proc`` (its fd links and its network namespace's
socket tables), and which processes navloop started."""

from __future__ import annotations

import ipaddress
import os
import socket
import struct
from pathlib import Path

TABLES = ("tcp", "tcp6", "udp", "udp6", "raw", "raw6")


def _address(hex_addr: str) -> str:
    """``0100007F:1B58`` -> ``127.0.0.1:7000`` (the kernel prints addresses as host-order words)."""
    addr, port = hex_addr.split(":")
    raw = bytes.fromhex(addr)
    words = struct.unpack(f"<{len(raw) // 4}I", raw)
    packed = struct.pack(f">{len(words)}I", *words)
    ip = ipaddress.ip_address(
        socket.inet_ntop(socket.AF_INET if len(packed) == 4 else socket.AF_INET6, packed)
    )
    return f"{ip}:{int(port, 16)}"


def _socket_table(pid: int) -> dict[str, str]:
    """Socket inode -> ``proto local-address`` for the network namespace of ``pid``."""
    table = {}
    for proto in TABLES:
        try:
            lines = Path(f"/proc/{pid}/net/{proto}").read_text().splitlines()[1:]
        except OSError:
            continue
        for line in lines:
            fields = line.split()
            if len(fields) > 9:
                table[fields[9]] = f"{proto} {_address(fields[1])}"
    return table


def inet_sockets(pid: int) -> list[str]:
    """``proto address:port`` of every IPv4/IPv6 socket process ``pid`` holds (empty if it is gone)."""
    try:
        links = [os.readlink(f) for f in Path(f"/proc/{pid}/fd").iterdir()]
    except OSError:
        return []
    inodes = [ln[len("socket:[") : -1] for ln in links if ln.startswith("socket:[")]
    if not inodes:
        return []
    table = _socket_table(pid)
    return sorted(table[i] for i in inodes if i in table)


def navloop_processes() -> list[int]:
    """Live processes started with navloop's environment (they carry ``NAVLOOP_NETWORK``)."""
    out = []
    for proc in Path("/proc").iterdir():
        if not proc.name.isdigit():
            continue
        try:
            if b"\0NAVLOOP_NETWORK=" in b"\0" + (proc / "environ").read_bytes():
                out.append(int(proc.name))
        except OSError:
            continue
    return sorted(out)
