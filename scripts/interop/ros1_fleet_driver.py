#!/usr/bin/env python3
"""A small rospy node for `lagoon run --ros` (Debian's ROS 1, /usr/bin/python3): it sends aPad
`--apad` a goal (`geometry_msgs/PoseStamped` on /apad_<id>/goal, latched, so the bridge gets
it when it subscribes), then listens to that aPad's odometry, true pose and battery, the clock
and /tf until `--count` odometry messages came (or `--timeout` wall seconds). Prints a JSON
summary last: first and last odometry (stamp, frames, position), the true poses' last
position, the clock's count, the /tf child frames, the last battery percentage.

    ROS_MASTER_URI=http://127.0.0.1:11311 /usr/bin/python3 scripts/interop/ros1_fleet_driver.py \\
        --apad 1 --goal 0 3 --count 100
"""

import argparse
import json
import threading
import time

import rospy
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import BatteryState
from tf2_msgs.msg import TFMessage


def stamp_ns(header):
    return header.stamp.secs * 1_000_000_000 + header.stamp.nsecs


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--apad", type=int, default=1)
    parser.add_argument("--goal", type=float, nargs=2, required=True)
    parser.add_argument("--count", type=int, required=True)
    parser.add_argument("--timeout", type=float, default=120.0)
    args = parser.parse_args()

    rospy.init_node("lagoon_test_fleet_driver", disable_signals=True)
    lock = threading.Lock()
    seen = {"odom": [], "truth": None, "clock": 0, "tf": set(), "battery": None}
    done = threading.Event()
    apad = f"/apad_{args.apad}"
    goal = rospy.Publisher(f"{apad}/goal", PoseStamped, queue_size=1, latch=True)
    message = PoseStamped()
    message.header.frame_id = "world"
    message.pose.position.x, message.pose.position.y = args.goal
    message.pose.orientation.w = 1.0
    goal.publish(message)

    def on_odom(msg):
        with lock:
            p = msg.pose.pose.position
            seen["odom"].append(
                {"t": stamp_ns(msg.header), "frame": msg.header.frame_id, "child": msg.child_frame_id,
                 "x": p.x, "y": p.y})
            if len(seen["odom"]) >= args.count:
                done.set()

    def on_truth(msg):
        with lock:
            p = msg.pose.position
            seen["truth"] = {"t": stamp_ns(msg.header), "frame": msg.header.frame_id, "x": p.x, "y": p.y}

    def on_clock(msg):
        with lock:
            seen["clock"] += 1

    def on_tf(msg):
        with lock:
            for t in msg.transforms:
                seen["tf"].add(f"{t.header.frame_id}->{t.child_frame_id}")

    def on_battery(msg):
        with lock:
            seen["battery"] = {"percentage": msg.percentage, "voltage": msg.voltage, "frame": msg.header.frame_id}

    rospy.Subscriber(f"{apad}/odom", Odometry, on_odom)
    rospy.Subscriber(f"/ground_truth{apad}/pose", PoseStamped, on_truth)
    rospy.Subscriber("/clock", Clock, on_clock)
    rospy.Subscriber("/tf", TFMessage, on_tf)
    rospy.Subscriber(f"{apad}/battery", BatteryState, on_battery)
    # Ready: the test starts `lagoon run` once this line is out.
    print("ready", flush=True)
    done.wait(args.timeout)
    with lock:
        odom = seen["odom"]
        print(json.dumps({
            "odom_count": len(odom),
            "first": odom[0] if odom else None,
            "last": odom[-1] if odom else None,
            "truth": seen["truth"],
            "clock": seen["clock"],
            "tf": sorted(seen["tf"]),
            "battery": seen["battery"],
            "goal_connections": goal.get_num_connections(),
        }))
    time.sleep(0.2)


if __name__ == "__main__":
    main()
