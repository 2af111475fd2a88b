#!/usr/bin/env python3
"""A small rospy node for `lagoon mission --ros` (Debian's ROS 1, /usr/bin/python3): it
subscribes to the clock, /tf, aPad `--apad`'s odometry and battery, aMussel `--amussel`'s
battery and true pose, and the planner's records (`/planner/events`, `/planner/cycles`,
`/mission/apads`, `/mission/amussels`, JSON `std_msgs/String`s), prints `ready`, and listens
until SIGTERM or SIGINT (or `--timeout` wall seconds). Prints a JSON summary last: each
topic's message count, the /tf child frames, the odometry's stamps and frames, the last
batteries, every planner event, and the orders the aPad was seen with.

    ROS_MASTER_URI=http://127.0.0.1:11311 /usr/bin/python3 scripts/interop/ros1_mission_listener.py
"""

import argparse
import json
import signal
import threading

import rospy
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import BatteryState
from std_msgs.msg import String
from tf2_msgs.msg import TFMessage


def stamp_ns(header):
    return header.stamp.secs * 1_000_000_000 + header.stamp.nsecs


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--apad", type=int, default=1)
    parser.add_argument("--amussel", type=int, default=1)
    parser.add_argument("--timeout", type=float, default=300.0)
    args = parser.parse_args()

    rospy.init_node("lagoon_test_mission_listener", disable_signals=True)
    done = threading.Event()
    for sig in (signal.SIGTERM, signal.SIGINT):
        signal.signal(sig, lambda *_: done.set())
    lock = threading.Lock()
    seen = {"counts": {}, "tf": set(), "odom": [], "apad_battery": None, "amussel_battery": None,
            "amussel_truth": None, "events": [], "cycles": 0, "orders": set(), "clock": []}

    def count(topic):
        seen["counts"][topic] = seen["counts"].get(topic, 0) + 1

    def on(topic, handle):
        def callback(msg):
            with lock:
                count(topic)
                handle(msg)
        return callback

    apad, amussel = f"apad_{args.apad}", f"amussel_{args.amussel}"

    def on_odom(msg):
        seen["odom"].append({"t": stamp_ns(msg.header), "frame": msg.header.frame_id,
                             "child": msg.child_frame_id})

    def on_apads(msg):
        for a in json.loads(msg.data)["apads"]:
            if a["id"] == args.apad and a["order"] is not None:
                seen["orders"].add(a["order"])

    subscriptions = [
        ("/clock", Clock, lambda m: seen["clock"].append(m.clock.secs * 1_000_000_000 + m.clock.nsecs)),
        ("/tf", TFMessage, lambda m: seen["tf"].update(
            f"{t.header.frame_id}->{t.child_frame_id}" for t in m.transforms)),
        (f"/{apad}/odom", Odometry, on_odom),
        (f"/{apad}/battery", BatteryState, lambda m: seen.update(apad_battery={
            "percentage": m.percentage, "frame": m.header.frame_id})),
        (f"/{amussel}/battery", BatteryState, lambda m: seen.update(amussel_battery={
            "percentage": m.percentage, "frame": m.header.frame_id, "t": stamp_ns(m.header)})),
        (f"/ground_truth/{amussel}/pose", PoseStamped, lambda m: seen.update(amussel_truth={
            "frame": m.header.frame_id, "xy": [m.pose.position.x, m.pose.position.y]})),
        ("/planner/events", String, lambda m: seen["events"].append(json.loads(m.data)["event"])),
        ("/planner/cycles", String, lambda m: seen.update(cycles=seen["cycles"] + 1)),
        ("/mission/apads", String, on_apads),
        ("/mission/amussels", String, lambda m: None),
    ]
    for topic, kind, handle in subscriptions:
        rospy.Subscriber(topic, kind, on(topic, handle), queue_size=1000)
    print("ready", flush=True)
    done.wait(args.timeout)
    with lock:
        seen["tf"] = sorted(seen["tf"])
        seen["orders"] = sorted(seen["orders"])
        print(json.dumps(seen), flush=True)
    rospy.signal_shutdown("done")


if __name__ == "__main__":
    main()
