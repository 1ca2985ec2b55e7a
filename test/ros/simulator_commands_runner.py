#!/usr/bin/python3
"""rostest node: simulator_node in lockstep against a scripted controller.

This node plays the MPC's part of the lockstep protocol: for every AUV odometry it publishes a
thrust command and a SolverDiagnostics, stamped with that odometry's stamp unless said otherwise.
The simulator's command watchdog runs with ~command_timeout 0.1 s (5 periods). The script:

  t < 1.0 s         f = (10, 10, -10, -10, 0, 0, 0, 0) N: a pure surge force of 4 * 0.866 * 10 N
  1.0 <= t < 1.2    commands with a NaN entry: rejected; the last valid command (stamped 0.98 s)
                    stays applied while it is at most 0.1 s old, then zero thrust
  1.2 <= t < 1.4    the surge command stamped 0.5 s before the odometry: accepted but stale, so
                    zero thrust
  t = 1.4           f1 = 50 N (outside the 40 N bound): counted, saturated to 40 N by the simulator
  1.42 <= t < 1.6   the surge command stamped 1 s ahead of the odometry (another clock): rejected;
                    the t = 1.4 command stays applied while fresh, then zero thrust
  t >= 1.6          zero thrust

and then checks the odometry, the applied thrust the simulator publishes, and its result JSON +
CSV (a row at t holds the thrust applied over the period before t).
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

from auv_docking.msg import SolverDiagnostics, ThrusterCommand

PKG = "auv_docking"
SURGE = [10.0, 10.0, -10.0, -10.0, 0.0, 0.0, 0.0, 0.0]
OVER = [50.0] + SURGE[1:]
ZERO = [0.0] * 8
PERIOD = 0.02
TIMEOUT = 0.1  # ~command_timeout of the simulator in simulator_commands.test


class SimulatorCommandsTest(unittest.TestCase):
    def setUp(self):
        # The result in a fresh directory of this run's own: no result of another run can be
        # taken for this one's.
        self.dir = tempfile.mkdtemp(prefix="auv_docking_simulator_commands_")
        self.addCleanup(shutil.rmtree, self.dir, True)
        self.result = os.path.join(self.dir, "result.json")
        self.sent = {"nan": 0, "old": 0, "ahead": 0, "over": 0}
        self.odom = []  # (t, x, u, finite)
        self.applied = {}  # t -> forces on /auv/applied_thrust
        self.thrust_pub = rospy.Publisher("/auv/thrust_cmd", ThrusterCommand, queue_size=10)
        self.diag_pub = rospy.Publisher("/mpc/diagnostics", SolverDiagnostics, queue_size=10)
        rospy.Subscriber("/auv/odom", Odometry, self.on_odom, queue_size=10)
        rospy.Subscriber("/auv/applied_thrust", ThrusterCommand, self.on_applied, queue_size=50)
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
        """(forces, stamp offset from the odometry [s], kind) for the odometry at t."""
        if t < 1.0 - 1e-9:
            return SURGE, 0.0, None
        if t < 1.2 - 1e-9:
            return SURGE[:3] + [float("nan")] + SURGE[4:], 0.0, "nan"
        if t < 1.4 - 1e-9:
            return SURGE, -0.5, "old"
        if t < 1.4 + 1e-9:
            return OVER, 0.0, "over"
        if t < 1.6 - 1e-9:
            return SURGE, 1.0, "ahead"
        return ZERO, 0.0, None

    @staticmethod
    def in_effect(t0):
        """The command the simulator must apply over the period starting at t0 (before its
        saturation to the 40 N bound), and whether its watchdog zeroes it there (the newest valid
        command older than TIMEOUT)."""
        if t0 < 1.0 - 1e-9:
            return SURGE, False
        if t0 < 1.2 - 1e-9:  # NaN rejected: the 0.98 s command while fresh
            return (SURGE, False) if t0 - 0.98 <= TIMEOUT + 1e-6 else (ZERO, True)
        if t0 < 1.4 - 1e-9:  # stamped 0.5 s back
            return ZERO, True
        if t0 < 1.6 - 1e-9:  # 50 N saturated to 40 N; the stamps ahead are rejected
            return (OVER, False) if t0 - 1.4 <= TIMEOUT + 1e-6 else (ZERO, True)
        return ZERO, False

    def on_applied(self, msg):
        self.applied[round(msg.header.stamp.to_sec(), 6)] = list(msg.forces)

    def on_odom(self, msg):
        t = msg.header.stamp.to_sec()
        p, v = msg.pose.pose.position, msg.twist.twist.linear
        values = [p.x, p.y, p.z, v.x, v.y, v.z, msg.pose.pose.orientation.w]
        self.odom.append((t, p.x, v.x, all(math.isfinite(x) for x in values)))
        forces, offset, kind = self.command_for(t)
        if kind:
            self.sent[kind] += 1
        cmd = ThrusterCommand()
        cmd.header.stamp = msg.header.stamp + rospy.Duration.from_sec(offset)
        cmd.forces = forces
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
        self.assertEqual(r["malformed_commands"], self.sent["ahead"])
        self.assertEqual(r["thrust_bound_violations"], self.sent["over"])
        # (At least: a re-published odometry is answered again.)
        self.assertGreaterEqual(self.sent["nan"], 10)
        self.assertGreaterEqual(self.sent["old"], 10)
        self.assertGreaterEqual(self.sent["ahead"], 9)
        self.assertEqual(r["deadline_misses"], 0)
        # Every period in which the watchdog zeroed the thrust, and no other, is counted.
        zeroed = [k * PERIOD for k in range(100) if self.in_effect(k * PERIOD)[1]]
        self.assertEqual(len(zeroed), 5 + 10 + 4)  # 1.10-1.18, 1.20-1.38, 1.52-1.58
        self.assertEqual(r["stale_command_periods"], len(zeroed))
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
        # The command in effect and the applied thrust of every period, in the CSV (row t: the
        # period before t) and on /auv/applied_thrust: the command saturated to the 40 N bound
        # (no thruster lag in the vehicle config).
        checked = 0
        for k in range(1, 101):
            t = round(k * PERIOD, 6)
            command, _ = self.in_effect((k - 1) * PERIOD)
            expected = [max(-40.0, min(40.0, f)) for f in command]
            for i, f in enumerate(expected):
                self.assertAlmostEqual(float(by_t[t]["cmd_%d" % (i + 1)]), command[i], places=9,
                                       msg="cmd_%d at t = %s" % (i + 1, t))
                self.assertAlmostEqual(float(by_t[t]["thrust_%d" % (i + 1)]), f, places=9,
                                       msg="thrust_%d at t = %s" % (i + 1, t))
            if t in self.applied:
                self.assertEqual(len(self.applied[t]), 8)
                for i, f in enumerate(expected):
                    self.assertAlmostEqual(self.applied[t][i], f, places=9,
                                           msg="applied_thrust[%d] at t = %s" % (i, t))
                checked += 1
        self.assertGreater(checked, 50, "too few /auv/applied_thrust messages received")
        # While zeroed (1.10-1.40 s) the damping slows the surge.
        self.assertLess(float(by_t[1.4]["auv_u"]), 0.8 * float(by_t[1.1]["auv_u"]))
        # Then zero thrust from 1.52 s on: slower at the end than after the last push.
        self.assertLess(float(by_t[2.0]["auv_u"]), float(by_t[1.52]["auv_u"]))


if __name__ == "__main__":
    rospy.init_node("simulator_commands_runner", anonymous=True)
    rostest.rosrun(PKG, "simulator_commands", SimulatorCommandsTest, sys.argv)
