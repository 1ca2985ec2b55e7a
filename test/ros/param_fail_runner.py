#!/usr/bin/python3
"""rostest node for *_param_fail.test (after ros_controllers): start a node with one bad
configuration value and check that it does not come up: it must exit with code 1, print a fatal
error naming the bad key (and value), and never advertise its command topic.

Private parameters:
  ~node      executable of auv_docking to start (mpc_node, simulator_node, disturbance_node)
  ~corrupt   which file gets the bad value: mpc | vehicle | scenario | camera | none
  ~find      text to replace in that file (must occur in it)
  ~replace   its replacement
  ~args      extra private parameters for the node, "name:=value name2:=value2"
  ~expect    substrings the error output must contain, separated by "|"
"""
import os
import shutil
import subprocess
import sys
import tempfile
import unittest

import rosgraph
import roslib.packages
import rospkg
import rospy
import rostest

PKG = "auv_docking"


class ParamFailTest(unittest.TestCase):
    def test_node_refuses_bad_config(self):
        root = rospkg.RosPack().get_path(PKG)
        files = {
            "mpc": os.path.join(root, "config", "mpc.yaml"),
            "vehicle": os.path.join(root, "config", "bluerov2_heavy.yaml"),
            "scenario": os.path.join(root, "config", "scenarios", "vertical.yaml"),
            "camera": os.path.join(root, "config", "camera.yaml"),
        }
        node = rospy.get_param("~node")
        corrupt = rospy.get_param("~corrupt")
        expect = [e for e in rospy.get_param("~expect").split("|") if e]
        if corrupt != "none":
            with open(files[corrupt]) as f:
                text = f.read()
            find, replace = rospy.get_param("~find"), rospy.get_param("~replace")
            self.assertIn(find, text, "test setup: '%s' not in %s" % (find, files[corrupt]))
            tmp = tempfile.mkdtemp(prefix="auv_docking_param_fail_")
            self.addCleanup(shutil.rmtree, tmp, True)
            bad = os.path.join(tmp, os.path.basename(files[corrupt]))
            with open(bad, "w") as f:
                f.write(text.replace(find, replace, 1))
            files[corrupt] = bad
        name = "param_fail_" + node
        found = roslib.packages.find_node(PKG, node)
        self.assertTrue(found, "test setup: executable %s of %s not found" % (node, PKG))
        cmd = [found[0], "__name:=" + name,
               "_mpc_config:=" + files["mpc"], "_vehicle_config:=" + files["vehicle"],
               "_scenario_file:=" + files["scenario"], "_camera_config:=" + files["camera"]]
        cmd += ["_" + a for a in rospy.get_param("~args", "").split()]
        proc = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, timeout=60,
                              universal_newlines=True)
        output = proc.stdout
        rospy.loginfo("%s exited with %d:\n%s", node, proc.returncode, output)
        self.assertEqual(proc.returncode, 1, "%s should exit 1 on a bad config; output:\n%s" % (node, output))
        self.assertIn("FATAL", output)
        for e in expect:
            self.assertIn(e, output, "the error should name '%s'; output:\n%s" % (e, output))
        # It never came up: no thrust command publisher was ever registered by it.
        master = rosgraph.Master("/param_fail_runner")
        publishers = dict(master.getSystemState()[0])
        self.assertNotIn("/" + name, publishers.get("/auv/thrust_cmd", []))


if __name__ == "__main__":
    rospy.init_node("param_fail_runner", anonymous=True)
    rostest.rosrun(PKG, "param_fail", ParamFailTest, sys.argv)
