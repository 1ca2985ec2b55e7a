#!/usr/bin/python3
"""rostest node: the controller dies mid-run and the simulator's command watchdog stops the thrust.

simulator_node and disturbance_node run a docking scenario with mpc_node. This node starts
simulator_node itself (as /simulator, with the parameters the .test file sets under /simulator
and its result file in a fresh temporary directory) and mpc_node (as /mpc, likewise) once it
listens to the topics: the simulator waits for the controller's first answer, so nothing of the run is
missed. When the simulated time reaches ~kill_at, this node sends SIGKILL to mpc_node. Then:

  - the thrust the simulator applies (auv/applied_thrust, and the run's CSV) is zero on every
    thruster from (stamp of the last command + ~command_timeout + 2 control periods) on, to the end
    of the run: the timeout, plus one period for the period in which the watchdog trips and one
    for a command the simulator may have received just before the kill and this node not;
  - the run ends by its timeout, and the result JSON counts every one of those periods in
    stale_command_periods;
  - no NaN anywhere: commands, applied thrust, odometry, the CSV, nan_commands = 0.

Private parameters:
  ~kill_at          simulated time at which mpc_node is killed [s]
  ~run_timeout      the simulator's ~timeout [s]
  ~command_timeout  the simulator's ~command_timeout [s]
  ~period           control period [s]
"""
import csv
import json
import math
import os
import shutil
import signal
import sys
import threading
import time
import subprocess
import tempfile
import unittest

import roslib.packages
import rospy
import rostest
from nav_msgs.msg import Odometry

from auv_docking.msg import ThrusterCommand

PKG = "auv_docking"


def finite(values):
    return all(math.isfinite(v) for v in values)


class MpcKillTest(unittest.TestCase):
    def setUp(self):
        # The result in a fresh directory of this run's own: no result of another run can be
        # taken for this one's.
        self.dir = tempfile.mkdtemp(prefix="auv_docking_mpc_kill_")
        self.addCleanup(shutil.rmtree, self.dir, True)
        self.result = os.path.join(self.dir, "result.json")
        self.kill_at = float(rospy.get_param("~kill_at"))
        self.run_timeout = float(rospy.get_param("~run_timeout"))
        self.command_timeout = float(rospy.get_param("~command_timeout"))
        self.period = float(rospy.get_param("~period", 0.02))
        self.lock = threading.Lock()
        self.commands = []  # (stamp, forces) from mpc_node
        self.applied = {}  # stamp -> forces applied by the simulator
        self.odom_t = -1.0
        self.odom_finite = True
        rospy.Subscriber("/auv/thrust_cmd", ThrusterCommand, self.on_command, queue_size=200)
        rospy.Subscriber("/auv/applied_thrust", ThrusterCommand, self.on_applied, queue_size=200)
        rospy.Subscriber("/auv/odom", Odometry, self.on_odom, queue_size=50)
        found = roslib.packages.find_node(PKG, "simulator_node")
        self.assertTrue(found, "test setup: executable simulator_node of %s not found" % PKG)
        self.sim = subprocess.Popen([found[0], "__name:=simulator", "_result_file:=" + self.result])
        self.addCleanup(self.stop_simulator)
        # The simulator re-sends its first odometry until the controller answers: once it is
        # here, this node's subscriptions are connected.
        deadline = time.time() + 30.0
        while self.odom_t < 0.0 and time.time() < deadline and not rospy.is_shutdown():
            time.sleep(0.01)
        self.assertGreaterEqual(self.odom_t, 0.0, "no odometry from the simulator")
        found = roslib.packages.find_node(PKG, "mpc_node")
        self.assertTrue(found, "test setup: executable mpc_node of %s not found" % PKG)
        self.mpc = subprocess.Popen([found[0], "__name:=mpc"])

    def stop_simulator(self):
        if self.sim.poll() is None:
            self.sim.terminate()
            try:
                self.sim.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.sim.kill()
                self.sim.wait()

    def tearDown(self):
        if self.mpc.poll() is None:
            self.mpc.kill()
        self.mpc.wait()

    def on_command(self, msg):
        with self.lock:
            self.commands.append((msg.header.stamp.to_sec(), list(msg.forces)))

    def on_applied(self, msg):
        with self.lock:
            self.applied[round(msg.header.stamp.to_sec(), 6)] = list(msg.forces)

    def on_odom(self, msg):
        p, v = msg.pose.pose.position, msg.twist.twist.linear
        with self.lock:
            self.odom_t = max(self.odom_t, msg.header.stamp.to_sec())
            self.odom_finite &= finite([p.x, p.y, p.z, v.x, v.y, v.z, msg.pose.pose.orientation.w])

    def test_kill(self):
        # Wait for the run to reach kill_at, then kill the controller.
        deadline = time.time() + 240.0
        first_t = None
        while time.time() < deadline and not rospy.is_shutdown():
            with self.lock:
                t = self.odom_t
            if first_t is None and t >= 0.0:
                first_t = t
            if t >= self.kill_at:
                break
            time.sleep(0.002)
        self.assertIsNotNone(first_t, "no odometry from the simulator")
        self.assertLess(first_t, self.kill_at, "test setup: joined after kill_at")
        self.assertGreaterEqual(t, self.kill_at,
                                "the run never reached kill_at = %s s" % self.kill_at)
        self.assertIsNone(self.mpc.poll(), "mpc_node exited by itself (code %s)" % self.mpc.poll())
        os.kill(self.mpc.pid, signal.SIGKILL)
        rospy.loginfo("killed mpc_node (pid %d) at t = %.3f s", self.mpc.pid, t)
        time.sleep(1.0)
        with self.lock:
            commands = list(self.commands)
        self.assertGreater(len(commands), 20, "mpc_node sent too few commands before the kill")
        t_last = max(s for s, _ in commands)
        # It was controlling: non-zero thrust shortly before the kill.
        self.assertTrue(any(max(abs(f) for f in d) > 1e-3 for s, d in commands
                            if s > self.kill_at - 0.5),
                        "no non-zero command in the last 0.5 s before the kill")
        self.assertGreater(t_last, self.kill_at - 1.0)
        zero_from = t_last + self.command_timeout + 2.0 * self.period
        self.assertLess(zero_from, self.run_timeout - 0.5,
                        "test setup: too little run after the kill")

        # The run ends by itself.
        deadline = time.time() + 240.0
        while (not os.path.exists(self.result) and time.time() < deadline
               and not rospy.is_shutdown()):
            time.sleep(0.1)
        time.sleep(0.5)  # the CSV is written right after the JSON
        self.assertTrue(os.path.exists(self.result), "simulator wrote no result file")
        with open(self.result) as f:
            r = json.load(f)
        rows = list(csv.DictReader(open(self.result[:-5] + ".csv")))
        with self.lock:
            applied = dict(self.applied)
            commands = list(self.commands)
            odom_finite = self.odom_finite

        # 1. Zero thrust within the timeout, to the end: on the published applied thrust...
        n_after = int(round((self.run_timeout - zero_from) / self.period))
        after = sorted(t for t in applied if t >= zero_from - 1e-6)
        self.assertGreater(len(after), n_after // 2, "too few auv/applied_thrust messages after "
                           "%.3f s: %d of %d" % (zero_from, len(after), n_after))
        for t in after:
            self.assertTrue(all(f == 0.0 for f in applied[t]),
                            "applied thrust %s at t = %.3f s, the last command was stamped %.3f s"
                            % (applied[t], t, t_last))
        # ... and on every period of the CSV.
        checked = 0
        for row in rows:
            if float(row["t"]) >= zero_from - 1e-6:
                for i in range(1, 9):
                    thrust = row["thrust_%d" % i]
                    self.assertEqual(float(thrust), 0.0,
                                     "thrust_%d = %s at t = %s" % (i, thrust, row["t"]))
                    self.assertEqual(float(row["cmd_%d" % i]), 0.0)
                checked += 1
        self.assertGreaterEqual(checked, n_after)

        # 2. The run's end and the watchdog's count: every period from the trip on.
        self.assertEqual(r["end_reason"], "timeout")
        self.assertAlmostEqual(r["sim_time_s"], self.run_timeout, delta=self.period / 2)
        self.assertGreaterEqual(r["stale_command_periods"], n_after)
        self.assertLessEqual(r["stale_command_periods"], len(rows))

        # 3. No NaN anywhere.
        self.assertEqual(r["nan_commands"], 0)
        self.assertEqual(r["malformed_commands"], 0)
        self.assertEqual(r["thrust_bound_violations"], 0)
        self.assertTrue(all(finite(d) for _, d in commands), "non-finite command")
        self.assertTrue(all(finite(d) for d in applied.values()), "non-finite applied thrust")
        self.assertTrue(odom_finite, "non-finite odometry")
        for row in rows:
            for k, v in row.items():
                self.assertTrue(math.isfinite(float(v)), "%s = %s at t = %s" % (k, v, row["t"]))


if __name__ == "__main__":
    rospy.init_node("mpc_kill_runner", anonymous=True)
    rostest.rosrun(PKG, "mpc_kill", MpcKillTest, sys.argv)
