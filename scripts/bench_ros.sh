#!/bin/bash
# The ROS bridges' cost on `lagoon dock` (calm scenario, thresholder only, 20 s simulated):
# plain, --ros2-bag, ROS 1 lock step with the rospy controller, ROS 1 free running with it
# listening. Needs the release build and Debian's ROS 1 (scripts/setup.sh). BENCHMARKS.md,
# "ROS bridges".
set -u
cd "$(dirname "${BASH_SOURCE[0]}")/.."
L=target/release/lagoon
export ROS_MASTER_URI=http://127.0.0.1:11511 ROS_IP=127.0.0.1 ROS_HOME=/tmp/roshome-bench
mkdir -p $ROS_HOME
run() { # name, args...
  local name=$1; shift
  /usr/bin/time -f "$name wall_s=%e peak_rss_kb=%M" $L dock --no-detector --duration-s 20 --out /tmp/bench-$name "$@" 2>&1 >/dev/null | grep -E "wall_s=|error:" | grep -v XDG
}
run plain
run ros2bag --ros2-bag
du -sh /tmp/bench-ros2bag/dock_ros2 /tmp/bench-ros2bag/dock.mcap
setsid roscore -p 11511 > /tmp/roscore-bench.log 2>&1 &
core=$!
sleep 4
/usr/bin/python3 scripts/interop/ros1_controller.py --count 200 --drive 0.0 --timeout 120 > /tmp/node-bench.out 2>&1 &
sleep 1
run lockstep --ros $ROS_MASTER_URI --ros-control external --lock-step
wait %2 2>/dev/null
/usr/bin/python3 scripts/interop/ros1_controller.py --count 200 --timeout 120 > /tmp/node-bench2.out 2>&1 &
sleep 1
run free --ros $ROS_MASTER_URI --realtime-factor 1000
sleep 2
kill -INT -- -"$core"
# What the node received in each ROS run (messages per topic).
for f in /tmp/node-bench.out /tmp/node-bench2.out; do
  /usr/bin/python3 -c "import json,sys; d=json.loads(open(sys.argv[1]).read().splitlines()[-1]); print(sys.argv[1], {k: len(v) for k, v in d.items()})" "$f"
done
