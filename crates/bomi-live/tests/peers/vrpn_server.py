"""A VRPN tracker server written from the VRPN protocol documentation (vrpn_Connection
framing, cookie, sender/type/UDP descriptions, vrpn_Tracker Pos_Quat), for bomi's tests.

It behaves like mainline servers where they differ from the minimum: it describes more
senders and types than the client needs (a button device, velocity reports), fills the
header's spare word with a sequence number, sends one report over TCP before the UDP
channel exists, and sends velocity reports and pings that a client must ignore.

Usage: vrpn_server.py --trackers Chest,LHand --sensors 2 --frames 50 [--version 07.35]
                      [--garbage] ; prints `PORT <n>` on stdout, then serves one client.
Each report: tracker t, sensor s, frame k: position (t + 0.1 s, 0.01 k, 1.5),
quaternion a rotation of 10° (t + 1) about z, x y z w order.
"""
import argparse
import math
import socket
import struct
import sys
import threading
import time

SENDER_DESCRIPTION, TYPE_DESCRIPTION, UDP_DESCRIPTION, DISCONNECT = -1, -2, -3, -5


def message(sender, kind, body, seq=0, t=None):
    t = time.time() if t is None else t
    sec, usec = int(t), int((t - int(t)) * 1e6)
    head = struct.pack(">IIIiiI", 24 + len(body), sec, usec, sender, kind, seq)
    pad = (-len(body)) % 8
    return head + body + b"\0" * pad


def description(name):
    raw = name.encode() + b"\0"
    return struct.pack(">I", len(raw)) + raw


def pos_quat(sensor, pos, quat):
    return struct.pack(">ii3d4d", sensor, 0, *pos, *quat)


def read_exact(conn, n):
    out = b""
    while len(out) < n:
        chunk = conn.recv(n - len(out))
        if not chunk:
            raise EOFError
        out += chunk
    return out


def read_client(conn, state):
    """Reads the client's messages: its UDP description, its own descriptions."""
    buf = b""
    try:
        while True:
            chunk = conn.recv(4096)
            if not chunk:
                return
            buf += chunk
            while len(buf) >= 24:
                length, _, _, sender, kind, _ = struct.unpack(">IIIiiI", buf[:24])
                padded = (length + 7) // 8 * 8
                if len(buf) < padded:
                    break
                body = buf[24:length]
                if kind == UDP_DESCRIPTION:
                    ip = body.split(b"\0")[0].decode()
                    state["udp"] = (ip, sender)
                elif kind in (SENDER_DESCRIPTION, TYPE_DESCRIPTION):
                    n = struct.unpack(">I", body[:4])[0]
                    state.setdefault("described", []).append(body[4 : 4 + n - 1].decode())
                buf = buf[padded:]
    except OSError:
        return


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--trackers", default="Tracker0")
    ap.add_argument("--sensors", type=int, default=1)
    ap.add_argument("--frames", type=int, default=50)
    ap.add_argument("--version", default="07.35")
    ap.add_argument("--garbage", action="store_true")
    a = ap.parse_args()
    trackers = a.trackers.split(",")

    srv = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    srv.bind(("127.0.0.1", 0))
    srv.listen(1)
    print("PORT", srv.getsockname()[1], flush=True)
    srv.settimeout(20)
    conn, _ = srv.accept()
    conn.settimeout(20)
    conn.sendall(("vrpn: ver. %s  0" % a.version).encode().ljust(24, b"\0"))
    theirs = read_exact(conn, 24)
    if not theirs.startswith(b"vrpn: ver. 07."):
        print("bad client cookie", theirs, file=sys.stderr)
        return 2
    if not a.version.startswith("07."):
        # A mainline server with another major version drops the connection.
        time.sleep(0.5)
        return 0
    state = {}
    threading.Thread(target=read_client, args=(conn, state), daemon=True).start()

    # Our ids deliberately differ from the client's: 0 is a button device.
    hello = message(0, SENDER_DESCRIPTION, description("Buttons0"))
    for i, t in enumerate(trackers):
        hello += message(10 + i, SENDER_DESCRIPTION, description(t))
    for tid, name in [(3, "vrpn_Base ping_message"), (4, "vrpn_Tracker Velocity"),
                      (7, "vrpn_Tracker Pos_Quat"), (8, "vrpn_Button Change")]:
        hello += message(tid, TYPE_DESCRIPTION, description(name))
    conn.sendall(hello)

    def report(t, s, k):
        ang = math.radians(10 * (t + 1)) / 2
        return message(10 + t, 7, pos_quat(s, (t + 0.1 * s, 0.01 * k, 1.5),
                                           (0.0, 0.0, math.sin(ang), math.cos(ang))), seq=k)

    # One report over TCP whatever the client asked for.
    conn.sendall(report(0, 0, 0) + message(0, 3, b""))
    time.sleep(0.2)  # let the client's descriptions (and UDP port) arrive
    udp = None
    if "udp" in state:
        udp = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        udp.connect(state["udp"])
    for k in range(1, a.frames):
        packet = b""
        for t in range(len(trackers)):
            for s in range(a.sensors):
                packet += report(t, s, k)
        packet += message(10, 4, pos_quat(0, (9.0, 9.0, 9.0), (0.0, 0.0, 0.0, 1.0)) + b"\0" * 8)
        if udp is not None:
            udp.send(packet)
            if a.garbage and k == a.frames // 2:
                udp.send(b"\xff\xff\xff\xff not vrpn")
                udp.send(report(0, 0, k)[:40])
        else:
            conn.sendall(packet)
        time.sleep(0.005)
    time.sleep(0.2)
    print("DESCRIBED", ",".join(state.get("described", [])), flush=True)
    conn.sendall(message(0, DISCONNECT, b""))
    time.sleep(0.2)
    conn.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
