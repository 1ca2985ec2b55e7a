#!/usr/bin/python3
"""rostest node: simulator_node in lockstep against a scripted controller.

This node plays the MPC's part of the lockstep protocol: for every AUV odometry it publishes a
thrust command and a SolverDiagnostics stamped with that odometry's stamp. The script:

  t < 1.0 s        f = (10, 10, -10, -10, 0, 0, 0, 0) N: a pure surge force of 4 * 0.866 * 10 N
  1.0 <= t < 1.2   commands with a NaN entry: rejected, the last valid command stays applied
  1.2 <= t < 1.4   commands with 7 entries: rejected the same way
  t = 1.4          f1 = 50 N (outside the 40 N bound): counted, saturated to 40 N by the simulator
  t > 1.4          zero thrust

and then checks the odometry and the simulator's result JSON + CSV.
"""
import csv
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
import time
import unittest

import roslib.packages
import rospy
import rostest
from nav_msgs.msg import Odometry
from std_msgs.msg import Float64MultiArray, MultiArrayDimension

from auv_docking.msg import SolverDiagnostics

PKG = "auv_docking"
SURGE = [10.0, 10.0, -10.0, -10.0, 0.0, 0.0, 0.0, 0.0]


class SimulatorCommandsTest(unittest.TestCase):
    def setUp(self):
        # The result in a fresh directory of this run's own: no result of another run can be
        # taken for this one's.
        self.dir = tempfile.mkdtemp(prefix="auv_docking_simulator_commands_")
        self.addCleanup(shutil.rmtree, self.dir, True)
        self.result = os.path.join(self.dir, "result.json")
        self.sent = {"nan": 0, "short": 0, "over": 0}
        self.odom = []  # (t, x, u, finite)
        self.thrust_pub = rospy.Publisher("/auv/thrust_cmd", Float64MultiArray, queue_size=10)
        self.diag_pub = rospy.Publisher("/mpc/diagnostics", SolverDiagnostics, queue_size=10)
        rospy.Subscriber("/auv/odom", Odometry, self.on_odom, queue_size=10)
        # simulator_node as /simulator (its other parameters are set by simulator_commands.test).
        # It cannot finish before this node answers its first odometry.
        found = roslib.packages.find_node(PKG, "simulator_node")
        self.assertTrue(found, "test setup: simulator_node of %s not found" % PKG)
        self.sim = subprocess.Popen([found[0], "__name:=simulator", "_result_file:=" + self.result])
        self.addCleanup(self.stop_simulator)

    def stop_simulator(self):
        if self.sim.poll() is None:
            self.sim.terminate()
            try:
                self.sim.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.sim.kill()
                self.sim.wait()

    def command_for(self, t):
        if t < 1.0 - 1e-9:
            return SURGE, None
        if t < 1.2 - 1e-9:
            return SURGE[:3] + [float("nan")] + SURGE[4:], "nan"
        if t < 1.4 - 1e-9:
            return SURGE[:7], "short"
        if t < 1.4 + 1e-9:
            return [50.0] + SURGE[1:], "over"
        return [0.0] * 8, None

    def on_odom(self, msg):
        t = msg.header.stamp.to_sec()
        p, v = msg.pose.pose.position, msg.twist.twist.linear
        values = [p.x, p.y, p.z, v.x, v.y, v.z, msg.pose.pose.orientation.w]
        self.odom.append((t, p.x, v.x, all(math.isfinite(x) for x in values)))
        data, kind = self.command_for(t)
        if kind:
            self.sent[kind] += 1
        cmd = Float64MultiArray()
        cmd.layout.dim = [MultiArrayDimension(label="thrusters", size=len(data), stride=len(data))]
        cmd.data = data
        self.thrust_pub.publish(cmd)
        d = SolverDiagnostics()
        d.header.stamp = msg.header.stamp
        d.status = "solved"
        d.solve_ms = 1.0
        d.latency_ms = 1.0
        d.period = 0.02
        self.diag_pub.publish(d)

    def test_commands(self):
        deadline = time.time() + 60.0
        while not os.path.exists(self.result) and time.time() < deadline and not rospy.is_shutdown():
            time.sleep(0.1)
        time.sleep(0.5)  # the CSV is written right after the JSON
        self.assertTrue(os.path.exists(self.result), "simulator wrote no result file")
        with open(self.result) as f:
            r = json.load(f)
        self.assertEqual(r["end_reason"], "timeout")
        self.assertTrue(all(ok for _, _, _, ok in self.odom), "non-finite odometry")
        # Every period was answered and simulated: stamps 0, 0.02, ..., 2.0.
        stamps = sorted(set(round(t, 6) for t, _, _, _ in self.odom))
        self.assertAlmostEqual(stamps[-1], 2.0, places=6)
        self.assertEqual(len(stamps), 101)
        # The rejected and out-of-bound commands are counted exactly.
        self.assertEqual(r["nan_commands"], self.sent["nan"])
        self.assertEqual(r["malformed_commands"], self.sent["short"])
        self.assertEqual(r["thrust_bound_violations"], self.sent["over"])
        self.assertGreater(self.sent["nan"], 5)
        self.assertGreater(self.sent["short"], 5)
        self.assertEqual(r["deadline_misses"], 0)
        rows = list(csv.DictReader(open(self.result[:-5] + ".csv")))
        by_t = {round(float(row["t"]), 6): row for row in rows}
        for row in rows:
            for k, v in row.items():
                self.assertTrue(math.isfinite(float(v)), "%s = %s at t = %s" % (k, v, row["t"]))
            self.assertLessEqual(abs(float(row["thrust_1"])), 40.0 + 1e-9)
        # Yaw π: a forward (body +x) surge force moves the AUV towards world −x. From rest under
        # 34.6 N against M = 17 kg (surge) and the damping, it is well under way after 1 s.
        x0 = float(by_t[0.0]["auv_x"])
        self.assertLess(float(by_t[1.0]["auv_x"]), x0 - 0.2)
        self.assertGreater(float(by_t[1.0]["auv_u"]), 0.3)
        # The rejected commands left the last valid one applied through 1.0 <= t <= 1.4.
        for t, row in by_t.items():
            if 1.0 <= t <= 1.4 + 1e-9:
                for i, f in enumerate(SURGE):
                    self.assertAlmostEqual(float(row["thrust_%d" % (i + 1)]), f, places=9,
                                           msg="thrust_%d at t = %s" % (i + 1, t))
        # 50 N was saturated to the 40 N bound (no thruster lag in the vehicle config).
        self.assertAlmostEqual(float(by_t[1.42]["thrust_1"]), 40.0, places=9)
        # Then zero thrust: the damping slows the surge.
        self.assertLess(float(by_t[2.0]["auv_u"]), float(by_t[1.42]["auv_u"]))


if __name__ == "__main__":
    rospy.init_node("simulator_commands_runner", anonymous=True)
    rostest.rosrun(PKG, "simulator_commands", SimulatorCommandsTest, sys.argv)
