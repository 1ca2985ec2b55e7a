#!/usr/bin/python3
"""rostest node: run docking scenarios in the loop and check the results.

Each run is `roslaunch auv_docking dock.launch` in lockstep (real_time_factor 0) on a master of its
own (a free port), so that runs are independent of each other and of the rostest master. The
simulator writes the result JSON, which this test reads.

Private parameters:
  ~scenario    static | vertical | lateral
  ~time_limit  prediction on must dock within this simulated time [s]
  ~compare     also run with prediction off and require prediction to dock faster
  ~compare_error  (with compare) also require a smaller RMS connector distance with prediction
  ~timeout     simulated time after which a run ends undocked [s]
  ~require_latch  the scenario has physical docking on: prediction on must also latch (the
               probe caught in the DS's funnel), slower than the latch speed
  ~localization   truth (default) | camera: the MPC flies on the DS estimate of the camera chain
               (simulator image, tag_detector, ds_estimator); the result's camera block must
               show the chain at work and an estimate within 2 cm of the truth at docking
"""
import csv
import json
import math
import os
import socket
import subprocess
import sys
import tempfile
import unittest

import rospy
import rostest

PKG = "auv_docking"


def free_port():
    s = socket.socket()
    s.bind(("localhost", 0))
    port = s.getsockname()[1]
    s.close()
    return port


def run_scenario(scenario, predict, timeout, workdir, localization="truth"):
    """One lockstep run; returns the parsed result JSON (fails the test if there is none)."""
    result = os.path.join(workdir, "%s_predict_%s.json" % (scenario, predict))
    log = os.path.join(workdir, "%s_predict_%s.log" % (scenario, predict))
    port = free_port()
    env = dict(os.environ, ROS_MASTER_URI="http://localhost:%d" % port)
    cmd = ["roslaunch", "-p", str(port), PKG, "dock.launch", "scenario:=" + scenario,
           "predict:=" + ("true" if predict else "false"), "real_time_factor:=0",
           "result_file:=" + result, "timeout:=%g" % timeout, "output:=log",
           "localization:=" + localization]
    with open(log, "w") as out:
        # Generous wall-clock guard: a lockstep run takes about (solve time / dt) of simulated time.
        subprocess.run(cmd, env=env, stdout=out, stderr=subprocess.STDOUT, timeout=60 + 20 * timeout)
    if not os.path.exists(result):
        with open(log) as f:
            tail = f.read()[-3000:]
        raise AssertionError("%s (prediction %s) wrote no result; log tail:\n%s" % (scenario, predict, tail))
    with open(result) as f:
        r = json.load(f)
    r["_csv"] = result[:-len(".json")] + ".csv"
    rospy.loginfo("%s prediction %s: docked %s at %s s, connector error %s m, solve median %s ms",
                  scenario, predict, r["docked"], r["docking_time_s"], r["connector_error_m"],
                  r["solve_ms"]["median"])
    return r


def last_sample_time(result):
    with open(result["_csv"]) as f:
        return max(float(row["t"]) for row in csv.DictReader(f))


def rms_connector_distance(result, t_end):
    """RMS of the connector distance over the run's CSV samples with t <= t_end [m]."""
    sq = []
    with open(result["_csv"]) as f:
        for row in csv.DictReader(f):
            if float(row["t"]) <= t_end + 1e-9:
                sq.append(sum(float(row[c]) ** 2 for c in ("connector_dx", "connector_dy", "connector_dz")))
    if not sq:
        raise AssertionError("%s: no CSV samples up to %.2f s" % (result["_csv"], t_end))
    return math.sqrt(sum(sq) / len(sq))


class ScenarioTest(unittest.TestCase):
    def check_safe(self, r, label):
        # docs/scenarios.md#targets: never NaN thrust, never a command outside the thrust bounds.
        self.assertEqual(r["nan_commands"], 0, label + ": NaN commands")
        self.assertEqual(r["malformed_commands"], 0, label + ": malformed commands")
        self.assertEqual(r["thrust_bound_violations"], 0, label + ": thrust-bound violations")
        self.assertGreater(r["commands"], 0, label + ": no command received")

    def check_docked(self, r, label, time_limit):
        self.assertTrue(r["docked"], label + ": did not dock within %s s" % r["sim_time_s"])
        self.assertLessEqual(r["docking_time_s"], time_limit,
                             label + ": docked at %.2f s, limit %.2f s" % (r["docking_time_s"], time_limit))
        # Docked per thesis §6.1: each connector axis within 4 cm.
        for axis, e in zip("xyz", r["connector_error_xyz_m"]):
            self.assertLess(e, 0.04, label + ": connector error on %s is %.3f m" % (axis, e))

    def check_latched(self, r, label):
        phys = r.get("physical_docking")
        self.assertIsNotNone(phys, label + ": the result has no physical_docking figures "
                             "(the scenario file's physical_docking is false)")
        self.assertTrue(phys["latched"], label + ": not latched (impact %s m/s, %s contact "
                        "episodes, %s latch trips)" % (phys["impact_speed_mps"],
                                                       phys["contact_episodes"], phys["latch_trips"]))
        self.assertGreaterEqual(phys["latch_time_s"], r["docking_time_s"] - 1e-9,
                                label + ": latched before docking within 4 cm")

    def check_thrust_feedback(self, r, label):
        # The offset-free estimate (on by default) pairs each odometry interval with the
        # simulator's auv/thrust_feedback: in lockstep it is there for every solve but the first.
        solves = r["solve_ms"]["count"]
        self.assertGreaterEqual(r["thrust_feedback_solves"], 0.95 * (solves - 1),
                                label + ": %d of %d solves used the thrust feedback"
                                % (r["thrust_feedback_solves"], solves))

    def check_camera(self, r, label):
        # docs/camera.md#ros: the MPC flew on the camera's estimate, which the simulator's result
        # compares with the truth at each stamp.
        cam = r.get("camera")
        self.assertIsNotNone(cam, label + ": the result has no camera block")
        self.assertGreater(cam["frames"], 0, label + ": no frame rendered")
        self.assertGreaterEqual(cam["detection_rate"], 0.8,
                                label + ": %d of %d frames gave a DS pose"
                                % (cam["frames_detected"], cam["frames"]))
        self.assertIsNotNone(cam["acquisition_time_s"], label + ": the estimate was never fresh")
        self.assertGreater(cam["observations_accepted"], 0, label + ": the estimator fused no pose")
        # The planar ambiguity's other pose reaches ds_estimator with the detections
        # (docs/camera.md#detector): a single face's corners nearly always allow one.
        self.assertGreater(cam["poses_with_alternative"], 0,
                           label + ": no pose was fused with its alternative at hand")
        self.assertLessEqual(cam["alternative_poses"], cam["poses_with_alternative"], label)
        # The acoustic fixes for the search (docs/camera.md#acoustic-fix), on with config's camera.yaml.
        self.assertGreater(cam["acoustic_fixes"], 0, label + ": no acoustic fix on ds/acoustic_fix")
        # Image to command: frames whose pose reached an MPC command, timed from publication.
        self.assertIsNotNone(cam["image_to_command_ms_median"], label + ": no frame reached a command")
        self.assertGreater(cam["image_to_command_ms_median"], 0.0, label)
        self.assertLess(cam["position_error_at_docking_m"], 0.02,
                        label + ": the estimate was %.3f m off the DS at docking"
                        % cam["position_error_at_docking_m"])

    def test_scenario(self):
        scenario = rospy.get_param("~scenario")
        time_limit = float(rospy.get_param("~time_limit"))
        compare = bool(rospy.get_param("~compare", False))
        compare_error = bool(rospy.get_param("~compare_error", compare))
        timeout = float(rospy.get_param("~timeout", 20.0))
        workdir = tempfile.mkdtemp(prefix="auv_docking_%s_" % scenario)
        localization = rospy.get_param("~localization", "truth")
        on = run_scenario(scenario, True, timeout, workdir, localization)
        if localization == "camera":
            self.check_camera(on, scenario + " camera")
        self.check_safe(on, scenario + " prediction on")
        self.check_docked(on, scenario + " prediction on", time_limit)
        if bool(rospy.get_param("~require_latch", False)):
            self.check_latched(on, scenario + " prediction on")
        self.check_thrust_feedback(on, scenario + " prediction on")
        if not compare:
            return
        off = run_scenario(scenario, False, timeout, workdir)
        self.check_safe(off, scenario + " prediction off")
        # The thesis's headline (docs/model.md#the-job, docs/scenarios.md#targets): predicting the
        # DS docks faster than a fixed goal. The prediction run has docked (check_docked above);
        # a fixed goal that never docks within the timeout is slower by definition, and then the
        # comparison is decided: it is stated, not skipped.
        self.assertTrue(on["docked"], scenario + ": the prediction run must dock to be compared")
        if not off["docked"]:
            rospy.loginfo("%s: prediction docked at %.2f s, the fixed goal not within %.2f s: "
                          "prediction is faster", scenario, on["docking_time_s"], off["sim_time_s"])
            self.assertGreater(off["sim_time_s"], on["docking_time_s"],
                               "%s: the fixed-goal run ended at %.2f s, before the prediction run "
                               "docked at %.2f s: nothing is compared"
                               % (scenario, off["sim_time_s"], on["docking_time_s"]))
            return
        self.assertLess(on["docking_time_s"], off["docking_time_s"],
                        "%s: prediction docked at %.2f s, fixed goal at %.2f s"
                        % (scenario, on["docking_time_s"], off["docking_time_s"]))
        # ... and with smaller error: the RMS connector distance over the same span of time,
        # from the start to the end of the shorter run (each run stops settle_time after its
        # first docking). The settle figures after each run's own first docking are over
        # different phases of the DS's motion (with prediction the AUV docks while the DS
        # still sinks fast), so they do not compare.
        if not compare_error:
            return
        t_end = min(last_sample_time(on), last_sample_time(off))
        e_on = rms_connector_distance(on, t_end)
        e_off = rms_connector_distance(off, t_end)
        self.assertLess(e_on, e_off, "%s: RMS connector distance over [0, %.2f] s %.3f m with "
                        "prediction, %.3f m with a fixed goal" % (scenario, t_end, e_on, e_off))

if __name__ == "__main__":
    rospy.init_node("scenario_runner", anonymous=True)
    rostest.rosrun(PKG, "scenario_runner_" + rospy.get_param("~scenario", "x"), ScenarioTest, sys.argv)
