#!/usr/bin/env python3
"""A client of the Foxglove WebSocket protocol (`foxglove.sdk.v1`, with `websocket-client`)
for `lagoon ... --live`: connects to URL, reads the server's advertised channels, subscribes
to TOPICS, and receives until each topic has COUNT messages or the server closes. Every
message is decoded with the schema the server advertised (protobuf: its FileDescriptorSet;
JSON: parsed), and the time messages are counted. Prints a JSON summary last: per topic the
messages received, the first and last log times (UTC ns), and a few decoded fields.

    .venv/bin/python scripts/interop/foxglove_live_client.py ws://127.0.0.1:8765 \\
        --topics /camera/image /apad/pose_estimate --count 10
"""

import argparse
import base64
import json
import struct
import time
from collections import defaultdict

import websocket
from google.protobuf import descriptor_pb2, descriptor_pool
from google.protobuf.message_factory import GetMessageClass

SUBPROTOCOL = "foxglove.sdk.v1"
MESSAGE_DATA, TIME = 1, 2


def connect(url, timeout_s):
    """Connects, retrying until the server listens or `timeout_s` passes."""
    deadline = time.monotonic() + timeout_s
    while True:
        try:
            return websocket.create_connection(url, subprotocols=[SUBPROTOCOL], timeout=timeout_s)
        except (ConnectionRefusedError, OSError):
            if time.monotonic() > deadline:
                raise
            time.sleep(0.1)


def decoder(channel):
    """A function from payload bytes to a decoded message, per the advertised schema."""
    if channel["encoding"] == "json":
        return lambda data: json.loads(data)
    assert channel["encoding"] == "protobuf", channel
    assert channel.get("schemaEncoding", "protobuf") == "protobuf", channel
    files = descriptor_pb2.FileDescriptorSet.FromString(base64.b64decode(channel["schema"]))
    pool = descriptor_pool.DescriptorPool()
    for file in files.file:
        pool.Add(file)
    cls = GetMessageClass(pool.FindMessageTypeByName(channel["schemaName"]))
    return cls.FromString


def fields(topic, message):
    """A few decoded fields to report."""
    if isinstance(message, dict):
        return {"keys": sorted(message)}
    out = {}
    if topic.endswith("/image") and hasattr(message, "format"):
        out = {"format": message.format, "jpeg": message.data[:2] == b"\xff\xd8", "bytes": len(message.data)}
    elif hasattr(message, "pose") and hasattr(message, "frame_id"):
        p = message.pose.position
        out = {"frame_id": message.frame_id, "x": p.x, "y": p.y}
    if hasattr(message, "timestamp") and message.HasField("timestamp"):
        out["timestamp_ns"] = message.timestamp.seconds * 1_000_000_000 + message.timestamp.nanos
    return out


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("url")
    parser.add_argument("--topics", nargs="+", required=True)
    parser.add_argument("--count", type=int, default=10)
    parser.add_argument("--timeout-s", type=float, default=120.0)
    args = parser.parse_args()

    ws = connect(args.url, args.timeout_s)
    assert ws.subprotocol == SUBPROTOCOL, ws.subprotocol
    server_info, channels = None, {}
    received = defaultdict(lambda: {"messages": 0, "first_log_time_ns": None, "last_log_time_ns": None})
    decoders, by_subscription, times = {}, {}, 0
    subscribed = False
    deadline = time.monotonic() + args.timeout_s
    while time.monotonic() < deadline:
        try:
            opcode, data = ws.recv_data()
        except websocket.WebSocketConnectionClosedException:
            break
        if opcode == websocket.ABNF.OPCODE_TEXT:
            op = json.loads(data)
            if op["op"] == "serverInfo":
                server_info = op
            elif op["op"] == "advertise":
                for c in op["channels"]:
                    channels[c["topic"]] = c
            if not subscribed and all(t in channels for t in args.topics):
                subscriptions = []
                for n, topic in enumerate(args.topics, start=1):
                    by_subscription[n] = topic
                    decoders[topic] = decoder(channels[topic])
                    subscriptions.append({"id": n, "channelId": channels[topic]["id"]})
                ws.send(json.dumps({"op": "subscribe", "subscriptions": subscriptions}))
                subscribed = True
        elif opcode == websocket.ABNF.OPCODE_BINARY:
            if data[0] == TIME:
                times += 1
                continue
            assert data[0] == MESSAGE_DATA, data[0]
            subscription, log_time = struct.unpack_from("<IQ", data, 1)
            topic = by_subscription[subscription]
            message = decoders[topic](data[13:])
            r = received[topic]
            r["messages"] += 1
            r["first_log_time_ns"] = r["first_log_time_ns"] or log_time
            r["last_log_time_ns"] = log_time
            r["last"] = fields(topic, message)
            if all(received[t]["messages"] >= args.count for t in args.topics):
                break
        elif opcode == websocket.ABNF.OPCODE_CLOSE:
            break
    ws.close()
    print(
        json.dumps(
            {
                "server": server_info and server_info.get("name"),
                "capabilities": server_info and server_info.get("capabilities"),
                "advertised": sorted(channels),
                "received": received,
                "time_messages": times,
            }
        )
    )


if __name__ == "__main__":
    main()
