#!/usr/bin/env python3
"""Reads a ROS 2 bag written by Lagoon with the `rosbags` package (the reader ROS tools and
Foxglove users reach for without a ROS install): the directory opens as a rosbag2 bag, every
message deserialises with the definitions stored in the bag, log times never go back, and
each message's header stamp equals its log time. Prints a JSON summary last: per topic its
type, count, frame ids, and the first and last message as plain values (and the last with
any `detections`).

    .venv/bin/python scripts/interop/ros2_bag_check.py BAG_DIR
"""

import json
import math
import sys
from pathlib import Path

import numpy as np
from rosbags.highlevel import AnyReader


def plain(value):
    """A deserialised message as JSON-able values (arrays as lists, bytes as their length,
    NaN, "not measured", as null)."""
    if isinstance(value, np.ndarray):
        return {"len": int(value.size)} if value.dtype == np.uint8 else plain(value.tolist())
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    if hasattr(value, "__dataclass_fields__"):
        return {k: plain(getattr(value, k)) for k in value.__dataclass_fields__ if k != "__msgtype__"}
    if isinstance(value, (np.integer, np.floating)):
        value = value.item()
    if isinstance(value, float) and math.isnan(value):
        return None
    return value


def main():
    bag = Path(sys.argv[1])
    topics, last_ns = {}, 0
    with AnyReader([bag]) as reader:
        assert reader.duration >= 0
        for connection, timestamp, raw in reader.messages():
            msg = reader.deserialize(raw, connection.msgtype)
            assert timestamp >= last_ns, "log times go back"
            last_ns = timestamp
            header = getattr(msg, "header", None)
            frames = set()
            if header is not None:
                stamp_ns = header.stamp.sec * 1_000_000_000 + header.stamp.nanosec
                assert stamp_ns == timestamp, (connection.topic, stamp_ns, timestamp)
                frames.add(header.frame_id)
            for t in getattr(msg, "transforms", []):
                stamp_ns = t.header.stamp.sec * 1_000_000_000 + t.header.stamp.nanosec
                assert stamp_ns == timestamp, (connection.topic, stamp_ns, timestamp)
                frames.add(f"{t.header.frame_id}->{t.child_frame_id}")
            entry = topics.setdefault(
                connection.topic,
                {"type": connection.msgtype, "count": 0, "frames": set(), "first": plain(msg)},
            )
            entry["count"] += 1
            entry["frames"] |= frames
            entry["last"] = plain(msg)
            entry["last_time_ns"] = timestamp
            if getattr(msg, "detections", None):
                entry["last_detected"] = plain(msg)
                entry["last_detected_time_ns"] = timestamp
    for entry in topics.values():
        entry["frames"] = sorted(entry["frames"])
    print(json.dumps({"topics": topics, "message_count": sum(t["count"] for t in topics.values())}))


if __name__ == "__main__":
    main()
