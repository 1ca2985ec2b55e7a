#!/usr/bin/python3
"""A real RViz under Xvfb with rviz/docking.rviz and the auv_docking/Docking display plugin: a
scene is published (rviz_scene.py: both vehicles at the scenario start), a screenshot is taken in
three phases and the pixels of the display's colours are counted. Asserts that

- both pyramids appear, one colour per vehicle (AUV pink, DS blue), with the predicted AUV path;
- a violated AUV FOV constraint turns the AUV pyramid red;
- docking turns the pyramids and connectors green;
- a pyramid message with a NaN is rejected: no pyramid is drawn.

The PNGs stay in ~output_dir (the build folder when run by catkin) for a person to look at."""
import os
import sys
import tempfile
import unittest

import rospy
import rostest

HERE = os.path.dirname(os.path.realpath(__file__))
sys.path.insert(0, HERE)
import rviz_scene  # noqa: E402
import rviz_xvfb  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(HERE))
CONFIG = os.path.join(ROOT, "rviz", "docking.rviz")

# The display's default colours (rviz/docking.rviz, fov_geometry.h).
COLOURS = {
    "auv": (255, 64, 200),
    "ds": (51, 110, 255),
    "violated": (255, 26, 26),
    "docked": (38, 220, 60),
    "auv_path": (255, 220, 0),
}
# Pixel counts on the 1280×800 screen: a pyramid face covers tens of thousands of pixels at the
# configured view; a colour swatch in the Displays panel about a hundred.
MIN_PYRAMID = 3000
MIN_PATH = 50


class RvizScreenshotTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_rviz_screenshot")
        # The screenshots are kept: in output_dir if given, else in a fresh temporary directory.
        cls.out = rospy.get_param("~output_dir", "") or tempfile.mkdtemp(prefix="auv_docking_rviz_")
        os.makedirs(cls.out, exist_ok=True)
        rospy.loginfo("screenshots in %s", cls.out)
        # Class cleanups run even when setUpClass fails half-way (unlike tearDownClass).
        cls.xvfb = rviz_xvfb.Xvfb()
        cls.addClassCleanup(cls.xvfb.close)
        cls.rviz = rviz_xvfb.start_rviz(cls.xvfb.display, CONFIG, os.path.join(cls.out, "rviz.log"))
        cls.addClassCleanup(rviz_xvfb.stop, cls.rviz)
        cls.scene = rviz_scene.ScenePublisher()
        cls.counts = {}

    def shoot(self, phase, ready):
        """Publishes `phase` until a screenshot satisfies ready(counts) or 60 s pass."""
        png = os.path.join(self.out, "rviz_%s.png" % phase)

        def attempt():
            self.assertIsNone(self.rviz.poll(), "rviz exited; see %s/rviz.log" % self.out)
            self.scene.publish(phase)
            rospy.sleep(1.0)
            counts = rviz_xvfb.colour_counts(rviz_xvfb.load_rgb(rviz_xvfb.screenshot(
                self.xvfb.display, png)), COLOURS)
            self.counts[phase] = counts
            return ready(counts)

        rviz_xvfb.wait_for(attempt, timeout=60.0, period=0.0)
        rospy.loginfo("%s: %s -> %s", phase, self.counts.get(phase), png)
        return self.counts[phase]

    def test_display(self):
        # rviz subscribes once the display plugin has loaded.
        self.assertTrue(rviz_xvfb.wait_for(self.scene.subscribed, timeout=90.0),
                        "rviz never subscribed to /mpc/fov_pyramids: the plugin did not load "
                        "(see %s/rviz.log)" % self.out)

        normal = self.shoot("normal", lambda c: c["auv"] > MIN_PYRAMID and c["ds"] > MIN_PYRAMID)
        self.assertGreater(normal["auv"], MIN_PYRAMID, normal)
        self.assertGreater(normal["ds"], MIN_PYRAMID, normal)
        self.assertGreater(normal["auv_path"], MIN_PATH, normal)

        # The AUV pyramid turns red; the DS pyramid keeps its blue.
        violated = self.shoot("violated",
                              lambda c: c["violated"] > normal["violated"] + MIN_PYRAMID)
        self.assertGreater(violated["violated"], normal["violated"] + MIN_PYRAMID, violated)
        self.assertLess(violated["auv"], 0.3 * normal["auv"], violated)
        self.assertGreater(violated["ds"], 0.7 * normal["ds"], violated)

        # Docked: pyramids and connectors green; only the hulls keep their vehicle colours.
        docked = self.shoot("docked", lambda c: c["docked"] > normal["docked"] + 2 * MIN_PYRAMID)
        self.assertGreater(docked["docked"], normal["docked"] + 2 * MIN_PYRAMID, docked)
        self.assertLess(docked["auv"], 0.5 * normal["auv"], docked)
        self.assertLess(docked["ds"], 0.5 * normal["ds"], docked)

        # A NaN in a pyramid: the display rejects the message (status error) and draws no pyramid;
        # only the hulls keep their colours.
        # (The AUV hull is a third of the normal pink pixels, the DS hull a tenth of the blue.)
        invalid = self.shoot("invalid", lambda c: c["auv"] < 0.5 * normal["auv"]
                             and c["ds"] < 0.3 * normal["ds"])
        self.assertLess(invalid["auv"], 0.5 * normal["auv"], invalid)
        self.assertLess(invalid["ds"], 0.3 * normal["ds"], invalid)
        self.assertLess(invalid["docked"], normal["docked"] + MIN_PYRAMID, invalid)


if __name__ == "__main__":
    rostest.rosrun("auv_docking", "test_rviz_screenshot", RvizScreenshotTest)
