#!/usr/bin/env python3
"""A small rospy node for `lagoon dock --ros` (Debian's ROS 1, /usr/bin/python3): it
subscribes to the camera, the clock, the aPad's odometry, battery, docks and true pose, and with `--drive U`
acts as the external controller, answering every `/apad/odom` with one
`geometry_msgs/Twist` (surge U m/s), and with `--shutter-at K` closes the shutter
(`std_msgs/Bool` on `/apad/shutter`) at the K-th. It exits after `--count` odometry messages (or
`--timeout` wall seconds) and prints a JSON summary last: what it received, with frame ids,
stamps, image encodings and sizes.

    ROS_MASTER_URI=http://127.0.0.1:11311 /usr/bin/python3 scripts/interop/ros1_controller.py \
        --count 30 --drive 0.3
"""

import argparse
import json
import threading
import time

import rospy
from geometry_msgs.msg import PoseStamped, Twist
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import BatteryState, CameraInfo, Image
from std_msgs.msg import Bool, String


def stamp_ns(header):
    return header.stamp.secs * 1_000_000_000 + header.stamp.nsecs


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--count", type=int, required=True)
    parser.add_argument("--drive", type=float)
    parser.add_argument("--shutter-at", type=int, help="close the shutter at this odometry message")
    parser.add_argument("--timeout", type=float, default=120.0)
    args = parser.parse_args()

    rospy.init_node("lagoon_test_controller", disable_signals=True)
    lock = threading.Lock()
    seen = {"odom": [], "image": [], "camera_info": [], "truth": [], "clock": [], "battery": [], "docks": []}
    done = threading.Event()
    command = shutter = None
    if args.drive is not None:
        command = rospy.Publisher("/apad/cmd_vel", Twist, queue_size=100)
        shutter = rospy.Publisher("/apad/shutter", Bool, queue_size=100)
        # Handshake: the bridge subscribes to its commands before it publishes anything; wait
        # for that so no answer is lost, then subscribe to the rest, /apad/odom last.
        start = time.monotonic()
        while command.get_num_connections() == 0 or shutter.get_num_connections() == 0:
            if time.monotonic() - start > args.timeout:
                raise SystemExit("no subscriber to /apad/cmd_vel and /apad/shutter")
            time.sleep(0.01)

    def on_image(msg):
        with lock:
            seen["image"].append(
                {"t": stamp_ns(msg.header), "frame": msg.header.frame_id, "encoding": msg.encoding,
                 "size": [msg.width, msg.height], "step": msg.step, "bytes": len(msg.data)})

    def on_info(msg):
        with lock:
            seen["camera_info"].append({"t": stamp_ns(msg.header), "frame": msg.header.frame_id,
                                        "K": list(msg.K)})

    def on_truth(msg):
        with lock:
            p = msg.pose.position
            seen["truth"].append({"t": stamp_ns(msg.header), "frame": msg.header.frame_id,
                                  "xy": [p.x, p.y]})

    def on_battery(msg):
        with lock:
            seen["battery"].append({"t": stamp_ns(msg.header), "frame": msg.header.frame_id,
                                    "percentage": msg.percentage, "voltage": msg.voltage})

    def on_docks(msg):
        with lock:
            seen["docks"].append(json.loads(msg.data))

    def on_clock(msg):
        with lock:
            seen["clock"].append(msg.clock.secs * 1_000_000_000 + msg.clock.nsecs)

    def on_odom(msg):
        if shutter is not None and args.shutter_at is not None and len(seen["odom"]) + 1 == args.shutter_at:
            shutter.publish(Bool(data=True))
            time.sleep(0.05)
        if command is not None:
            twist = Twist()
            twist.linear.x = args.drive
            command.publish(twist)
        with lock:
            if len(seen["odom"]) >= args.count:
                return
            p = msg.pose.pose.position
            seen["odom"].append({"t": stamp_ns(msg.header), "frame": msg.header.frame_id,
                                 "child": msg.child_frame_id, "xy": [p.x, p.y]})
            if len(seen["odom"]) >= args.count:
                done.set()

    rospy.Subscriber("/camera/image_raw", Image, on_image, queue_size=100)
    rospy.Subscriber("/camera/camera_info", CameraInfo, on_info, queue_size=100)
    rospy.Subscriber("/ground_truth/apad/pose", PoseStamped, on_truth, queue_size=100)
    rospy.Subscriber("/clock", Clock, on_clock, queue_size=100)
    rospy.Subscriber("/apad/battery", BatteryState, on_battery, queue_size=100)
    rospy.Subscriber("/apad/docks", String, on_docks, queue_size=100)
    time.sleep(0.5)
    rospy.Subscriber("/apad/odom", Odometry, on_odom, queue_size=100)
    done.wait(args.timeout)
    time.sleep(0.3)
    with lock:
        print(json.dumps(seen), flush=True)
    rospy.signal_shutdown("done")


if __name__ == "__main__":
    main()
