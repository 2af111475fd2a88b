#!/usr/bin/env python3
"""A stand-in for a real aPad on `lagoon amussel-feed`'s UDP JSON protocol, in plain Python
(socket and json from the standard library; README "The simulated-aMussel feed"). It binds
127.0.0.1 on a free port and prints `ready PORT`; the feed is then started with `--to` that
port. The client reads the first period's packets, says it holds aMussel `--dock` (an
`apad_status` with `docked: [ID]` at `--at X Y`), follows the packets until five periods after
the aMussel first reports charging, then releases it (`docked: []`) at `--release-at X Y` and
waits until it reports not charging. Prints every packet it received, in order, as one JSON
list last.

    /usr/bin/python3 scripts/interop/amussel_feed_client.py --feed 127.0.0.1:47800 --dock 3 \\
        --at 12 5 --release-at 14 5
"""

import argparse
import json
import socket
import time


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--feed", required=True, help="the feed's --bind address, HOST:PORT")
    parser.add_argument("--apad", type=int, default=1)
    parser.add_argument("--dock", type=int, required=True)
    parser.add_argument("--at", type=float, nargs=2, required=True)
    parser.add_argument("--release-at", type=float, nargs=2, required=True)
    parser.add_argument("--timeout", type=float, default=60.0)
    args = parser.parse_args()
    host, port = args.feed.rsplit(":", 1)
    feed = (host, int(port))

    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("127.0.0.1", 0))
    sock.settimeout(20.0)
    print(f"ready {sock.getsockname()[1]}", flush=True)
    deadline = time.monotonic() + args.timeout
    packets = []

    def receive():
        if time.monotonic() > deadline:
            raise SystemExit(f"timed out after {len(packets)} packets")
        data, _ = sock.recvfrom(65536)
        packet = json.loads(data)
        if packet.get("type") != "amussel":
            raise SystemExit(f"not an aMussel packet: {packet}")
        packets.append(packet)
        return packet

    def status(docked, position):
        message = {"type": "apad_status", "apad_id": args.apad, "docked": docked,
                   "position": {"x_m": position[0], "y_m": position[1]}}
        sock.sendto(json.dumps(message).encode(), feed)

    # The first period: every aMussel once, sequence 0.
    while receive()["sequence"] == 0:
        pass
    status([args.dock], args.at)
    docked_from = None
    while True:
        p = receive()
        if docked_from is None and p["agent_id"] == args.dock and p["charging"]:
            docked_from = p["sequence"]
        # A packet of period d + 5 means period d + 4 is complete (each period in id order).
        if docked_from is not None and p["sequence"] >= docked_from + 5:
            break
    status([], args.release_at)
    while True:
        p = receive()
        if p["agent_id"] == args.dock and not p["charging"]:
            break
    print(json.dumps(packets), flush=True)


if __name__ == "__main__":
    main()
