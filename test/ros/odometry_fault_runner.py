#!/usr/bin/python3
"""rostest node: mpc_node under bad odometry (wall-clock time, no simulator).

It publishes AUV and DS odometry of the default start (docs/scenarios.md#start-states: AUV 2.5 m
from the docked pose, so the MPC commands non-zero thrust) at the control rate, stamped with the
current time, and records every thrust command.

  ~fault = nan      for a while every odometry carries NaN/inf (AUV position NaN, DS twist inf),
                    then valid odometry resumes: no thrust command may ever be non-finite, and the
                    node must still be answering afterwards.
  ~fault = stop     the odometry stops: within ~odom_timeout (+ one control period and a margin
                    for message delivery) the thrust must go to zero and stay zero, and those
                    zero commands keep the stamp of the last odometry (their age is that of the
                    state, msg/ThrusterCommand.msg).
  ~fault = ahead    for a while the odometry is stamped 1000 s ahead of the clock, then it is
                    stamped right again: no command may answer the odometry from the future, and
                    the node must control again afterwards (it used to wait for the future time).
"""
import math
import sys
import threading
import time
import unittest

import rospy
import rostest
from nav_msgs.msg import Odometry
from auv_docking.msg import SolverDiagnostics, ThrusterCommand

PKG = "auv_docking"
RATE = 50.0  # Hz, the control period of config/mpc.yaml


def odometry(stamp, frame, x, y, z, yaw):
    m = Odometry()
    m.header.stamp = stamp
    m.header.frame_id = "world"
    m.child_frame_id = frame
    m.pose.pose.position.x, m.pose.pose.position.y, m.pose.pose.position.z = x, y, z
    m.pose.pose.orientation.w = math.cos(yaw / 2)
    m.pose.pose.orientation.z = math.sin(yaw / 2)
    return m


class OdometryFaultTest(unittest.TestCase):
    def setUp(self):
        self.lock = threading.Lock()
        self.commands = []  # (receipt wall time, forces)
        self.stamps = []  # (receipt wall time, header.stamp [s])
        self.last_odom_stamp = None
        self.statuses = []
        self.auv_pub = rospy.Publisher("/auv/odom", Odometry, queue_size=10)
        self.ds_pub = rospy.Publisher("/ds/odom", Odometry, queue_size=10)
        rospy.Subscriber("/auv/thrust_cmd", ThrusterCommand, self.on_thrust)
        rospy.Subscriber("/mpc/diagnostics", SolverDiagnostics, self.on_diag)
        deadline = time.time() + 30.0
        while (self.auv_pub.get_num_connections() == 0 or self.ds_pub.get_num_connections() == 0) \
                and time.time() < deadline and not rospy.is_shutdown():
            time.sleep(0.05)
        self.assertGreater(self.auv_pub.get_num_connections(), 0, "mpc_node did not subscribe to /auv/odom")

    def on_thrust(self, msg):
        with self.lock:
            self.commands.append((time.time(), list(msg.forces)))
            self.stamps.append((time.time(), msg.header.stamp.to_sec()))

    def on_diag(self, msg):
        with self.lock:
            self.statuses.append(msg.status)

    def publish_for(self, seconds, bad=False, ahead_s=0.0):
        period = 1.0 / RATE
        end = time.time() + seconds
        while time.time() < end and not rospy.is_shutdown():
            stamp = rospy.Time.now() + rospy.Duration(ahead_s)
            auv = odometry(stamp, "auv/base_link", 3.5, 0.4, -2.3, math.pi)
            ds = odometry(stamp, "ds/base_link", 0.0, 0.0, -2.0, 0.0)
            if bad:
                auv.pose.pose.position.x = float("nan")
                ds.twist.twist.linear.z = float("inf")
            self.ds_pub.publish(ds)
            self.auv_pub.publish(auv)
            if ahead_s == 0.0:
                self.last_odom_stamp = stamp.to_sec()
            time.sleep(period)

    def commands_since(self, t0):
        with self.lock:
            return [(t, d) for t, d in self.commands if t >= t0]

    def test_fault(self):
        fault = rospy.get_param("~fault")
        timeout = float(rospy.get_param("~odom_timeout"))
        self.publish_for(2.0)
        warm = self.commands_since(0.0)
        self.assertGreater(len(warm), 10, "mpc_node sent no commands for valid odometry")
        self.assertTrue(any(max(abs(f) for f in d) > 1e-3 for _, d in warm),
                        "2.5 m from the docked pose the MPC should command non-zero thrust")
        if fault == "nan":
            self.publish_for(1.0, bad=True)
            t_resume = time.time()
            self.publish_for(2.0)
            with self.lock:
                all_cmds = list(self.commands)
            for _, d in all_cmds:
                self.assertEqual(len(d), 8)
                self.assertTrue(all(math.isfinite(f) for f in d), "non-finite thrust %s" % d)
            after = self.commands_since(t_resume + 0.5)
            self.assertGreater(len(after), 10, "mpc_node stopped answering after NaN odometry")
            self.assertTrue(any(max(abs(f) for f in d) > 1e-3 for _, d in after),
                            "mpc_node does not control after valid odometry resumed")
        elif fault == "stop":
            t_stop = time.time()
            time.sleep(timeout + 1.5)
            after = self.commands_since(t_stop)
            zeros = [t for t, d in after if all(f == 0.0 for f in d)]
            self.assertTrue(zeros, "no zero-thrust command after the odometry stopped")
            # Zero within the timeout, plus one watchdog period and 0.2 s for delivery.
            self.assertLess(zeros[0] - t_stop, timeout + 1.0 / RATE + 0.2)
            # ... and it stays zero.
            for t, d in after:
                if t > zeros[0]:
                    self.assertTrue(all(f == 0.0 for f in d), "thrust %s after going to zero" % d)
            with self.lock:
                self.assertIn("stale_odometry", self.statuses)
                stamps_after = [(t, s) for t, s in self.stamps if t > zeros[0]]
            # Stamped with the stale odometry: older than the timeout when they arrive, so a
            # command watchdog downstream zeroes the thrust too.
            self.assertTrue(stamps_after)
            for t, s in stamps_after:
                self.assertLessEqual(s, self.last_odom_stamp + 1e-9)
                self.assertGreater(t - s, timeout, "zero command stamped %.3f s" % s)
        elif fault == "ahead":
            t_ahead = time.time()
            self.publish_for(0.5, ahead_s=1000.0)
            t_resume = time.time()
            self.publish_for(2.0)
            with self.lock:
                stamps = list(self.stamps)
            for t, s in stamps:
                self.assertLess(s, t + 10.0, "a command answered odometry stamped %.3f s (at %.3f s)" % (s, t))
            after = self.commands_since(t_resume + 0.5)
            self.assertGreater(len(after), 10, "mpc_node stopped answering after odometry from the future")
            self.assertTrue(any(max(abs(f) for f in d) > 1e-3 for _, d in after),
                            "mpc_node does not control after the odometry's stamps came right")
            self.assertTrue(t_ahead < t_resume)
        else:
            self.fail("unknown ~fault '%s'" % fault)


if __name__ == "__main__":
    rospy.init_node("odometry_fault_runner", anonymous=True)
    rostest.rosrun(PKG, "odometry_fault_" + rospy.get_param("~fault", "x"), OdometryFaultTest, sys.argv)
