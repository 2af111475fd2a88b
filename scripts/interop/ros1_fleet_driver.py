#!/usr/bin/env python3
"""A small rospy node for `lagoon run --ros` (Debian's ROS 1, /usr/bin/python3). With `--goal X
Y` it sends aPad `--apad` a goal (`geometry_msgs/PoseStamped` on /apad_<id>/goal, latched, so
the bridge gets it when it subscribes); with `--drive U` it is a lock-step controller that
answers every odometry message of that aPad with one `geometry_msgs/Twist` (surge U m/s) on
/apad_<id>/cmd_vel, subscribing to the odometry only once the bridge has subscribed to its
commands, so no answer is lost. It listens to that aPad's odometry, true pose and battery,
aMussel 1's battery, the clock and /tf until `--count` odometry messages came (or `--timeout`
wall seconds). Prints a JSON summary last: first and last odometry (stamp, frames, position),
the true poses' last position, the clock's count, the /tf child frames, the last battery
percentages.

    ROS_MASTER_URI=http://127.0.0.1:11311 /usr/bin/python3 scripts/interop/ros1_fleet_driver.py \\
        --apad 1 --goal 0 3 --count 100
"""

import argparse
import json
import threading
import time

import rospy
from geometry_msgs.msg import PoseStamped, Twist
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import BatteryState
from tf2_msgs.msg import TFMessage


def stamp_ns(header):
    return header.stamp.secs * 1_000_000_000 + header.stamp.nsecs


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--apad", type=int, default=1)
    how = parser.add_mutually_exclusive_group(required=True)
    how.add_argument("--goal", type=float, nargs=2)
    how.add_argument("--drive", type=float)
    parser.add_argument("--count", type=int, required=True)
    parser.add_argument("--timeout", type=float, default=120.0)
    args = parser.parse_args()

    rospy.init_node("lagoon_test_fleet_driver", disable_signals=True)
    lock = threading.Lock()
    seen = {"odom": [], "truth": None, "clock": 0, "tf": set(), "battery": None, "amussel_battery": None}
    done = threading.Event()
    apad = f"/apad_{args.apad}"
    goal = command = None
    if args.goal is not None:
        goal = rospy.Publisher(f"{apad}/goal", PoseStamped, queue_size=1, latch=True)
        message = PoseStamped()
        message.header.frame_id = "world"
        message.pose.position.x, message.pose.position.y = args.goal
        message.pose.orientation.w = 1.0
        goal.publish(message)
    else:
        command = rospy.Publisher(f"{apad}/cmd_vel", Twist, queue_size=100)

    def on_odom(msg):
        if command is not None:
            twist = Twist()
            twist.linear.x = args.drive
            command.publish(twist)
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

    def on_amussel_battery(msg):
        with lock:
            seen["amussel_battery"] = {"percentage": msg.percentage, "frame": msg.header.frame_id,
                                       "t": stamp_ns(msg.header)}

    rospy.Subscriber(f"/ground_truth{apad}/pose", PoseStamped, on_truth)
    rospy.Subscriber("/clock", Clock, on_clock)
    rospy.Subscriber("/tf", TFMessage, on_tf)
    rospy.Subscriber(f"{apad}/battery", BatteryState, on_battery)
    rospy.Subscriber("/amussel_1/battery", BatteryState, on_amussel_battery)
    if command is None:
        rospy.Subscriber(f"{apad}/odom", Odometry, on_odom)
    # Ready: the test starts `lagoon run` once this line is out.
    print("ready", flush=True)
    if command is not None:
        start = time.monotonic()
        while command.get_num_connections() == 0:
            if time.monotonic() - start > args.timeout:
                raise SystemExit(f"no subscriber to {apad}/cmd_vel")
            time.sleep(0.01)
        rospy.Subscriber(f"{apad}/odom", Odometry, on_odom, queue_size=100)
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
            "amussel_battery": seen["amussel_battery"],
            "goal_connections": goal.get_num_connections() if goal else None,
        }))
    time.sleep(0.2)


if __name__ == "__main__":
    main()
