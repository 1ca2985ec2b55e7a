#!/usr/bin/python3
"""The install space works on its own: the build tree is installed into a fresh temporary
directory (DESTDIR), and `roslaunch auv_docking dock.launch` of the static scenario (headless,
lockstep) runs from it to a docked result, in a clean environment that has only the install
space's setup.bash sourced and in which the source tree, the build tree and the devel space are
hidden (a private mount namespace with an empty tmpfs over each): a node, launch file or config
that the install rules miss, or a path into the source tree, makes the run fail.

  /usr/bin/python3 test/install/test_install_space.py [--build-dir .ws/build] [--text]

roslaunch holds /tmp/auv_rostest.lock (as every rostest and roslaunch of the package's tests do)
unless a calling process already holds it.
"""
import glob
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import unittest

HERE = os.path.dirname(os.path.realpath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
PKG = "auv_docking"
LOCK = "/tmp/auv_rostest.lock"
# Wall-clock bound of the docking run: a hung run fails instead of blocking the test suite.
RUN_LIMIT_S = 900


def build_dir_arg():
    for i, a in enumerate(sys.argv):
        if a == "--build-dir" and i + 1 < len(sys.argv):
            return os.path.realpath(sys.argv[i + 1])
        if a.startswith("--build-dir="):
            return os.path.realpath(a.split("=", 1)[1])
    return os.path.join(ROOT, ".ws", "build")


BUILD_DIR = build_dir_arg()


def cmake_cache(build_dir):
    cache = {}
    with open(os.path.join(build_dir, "CMakeCache.txt")) as f:
        for line in f:
            if ":" in line and "=" in line and not line.startswith(("#", "//")):
                key, value = line.rstrip("\n").split("=", 1)
                cache[key.split(":")[0]] = value
    return cache


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def lock_held_by_caller():
    """True when a process that this one descends from holds the flock on LOCK (a test suite run
    under `flock /tmp/auv_rostest.lock ...`): taking it again would wait for ever."""
    try:
        inode = os.stat(LOCK).st_ino
        with open("/proc/locks") as f:
            holders = {int(w[4]) for w in (l.split() for l in f)
                       if len(w) > 5 and w[1] == "FLOCK" and w[5].split(":")[-1] == str(inode)}
    except (OSError, ValueError, IndexError):
        return False
    pid = os.getpid()
    while pid > 1:
        if pid in holders:
            return True
        try:
            with open("/proc/%d/stat" % pid) as f:
                pid = int(f.read().rsplit(")", 1)[1].split()[1])
        except (OSError, ValueError, IndexError):
            return False
    return False


def outermost(paths):
    """The paths that lie inside no other one of them."""
    real = sorted({os.path.realpath(p) for p in paths if p and os.path.isdir(p)})
    return [p for p in real if not any(p != q and p.startswith(q + os.sep) for q in real)]


class InstallSpaceTest(unittest.TestCase):

    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="auv_docking_install_")
        cls.cache = cmake_cache(BUILD_DIR)
        cls.prefix = cls.cache["CMAKE_INSTALL_PREFIX"]
        cls.destdir = os.path.join(cls.tmp, "destdir")
        cls.install = cls.destdir + cls.prefix
        env = {k: v for k, v in os.environ.items() if k not in ("MAKEFLAGS", "MFLAGS", "MAKELEVEL")}
        env["DESTDIR"] = cls.destdir
        log = os.path.join(cls.tmp, "install.log")
        with open(log, "w") as out:
            cls.install_rc = subprocess.call(
                ["cmake", "--build", BUILD_DIR, "--target", "install", "--", "-j1"],
                env=env, stdout=out, stderr=subprocess.STDOUT)
        with open(log) as f:
            cls.install_log = f.read()

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def setUp(self):
        self.assertEqual(self.install_rc, 0, "install into DESTDIR=%s failed:\n%s"
                         % (self.destdir, self.install_log[-3000:]))

    def test_1_install_rules_cover_the_package(self):
        share = os.path.join(self.install, "share", PKG)
        expected = ["setup.bash", "share/%s/package.xml" % PKG,
                    "share/%s/plugin_description.xml" % PKG]
        # What the build made: every library of the package and every node.
        devel = self.cache["CATKIN_DEVEL_PREFIX"]
        built = sorted(glob.glob(os.path.join(devel, "lib", "lib%s_*.so" % PKG)) +
                       glob.glob(os.path.join(devel, "lib", PKG, "*_node")))
        self.assertTrue(any(b.endswith("_node") for b in built), "no nodes in %s" % devel)
        self.assertIn(os.path.join(devel, "lib", "libauv_docking_rviz_plugin.so"), built)
        expected += [os.path.relpath(b, devel) for b in built]
        for node in sorted(glob.glob(os.path.join(ROOT, "src", "ros", "*_node.cpp"))):
            expected.append("lib/%s/%s" % (PKG, os.path.basename(node)[:-4]))
        for d in ("launch", "config", "rviz"):
            for dirpath, _, names in os.walk(os.path.join(ROOT, d)):
                for n in names:
                    expected.append("share/%s/%s" % (PKG, os.path.relpath(os.path.join(dirpath, n), ROOT)))
        for h in glob.glob(os.path.join(ROOT, "include", PKG, "**", "*.h"), recursive=True):
            expected.append("include/" + os.path.relpath(h, os.path.join(ROOT, "include")))
        for m in glob.glob(os.path.join(ROOT, "msg", "*.msg")):
            name = os.path.basename(m)[:-4]
            expected += ["share/%s/msg/%s.msg" % (PKG, name), "include/%s/%s.h" % (PKG, name)]
        self.assertGreater(len(expected), 30)
        missing = [e for e in expected if not os.path.exists(os.path.join(self.install, e))]
        self.assertEqual(missing, [], "not installed into %s" % self.install)
        self.assertTrue(glob.glob(os.path.join(self.install, "lib", "python3*", "dist-packages",
                                               PKG, "msg", "_SolverDiagnostics.py")),
                        "the Python messages are not installed")
        self.assertTrue(os.path.isdir(share))

    def test_2_dock_launch_docks_from_the_install_space(self):
        out_dir = os.path.join(self.tmp, "run")
        home = os.path.join(self.tmp, "home")
        os.makedirs(out_dir)
        os.makedirs(home)
        result = os.path.join(out_dir, "static.json")
        hidden = outermost([ROOT, BUILD_DIR, self.cache.get("CATKIN_DEVEL_PREFIX", "")])
        self.assertIn(os.path.realpath(ROOT), hidden)
        for h in hidden:
            self.assertFalse(os.path.realpath(self.tmp).startswith(h + os.sep),
                             "the temporary directory %s is inside %s" % (self.tmp, h))
        port = free_port()
        script = "\n".join([
            "set -eu",
            # An empty tmpfs over the source tree, the build tree and the devel space: only the
            # install space and the system are left.
            *["mount -t tmpfs -o size=1m auv_docking_hidden '%s'" % h for h in hidden],
            "test ! -e '%s/package.xml'" % ROOT,
            "set +u; source '%s/setup.bash'; set -u" % self.install,
            'echo "ROS_PACKAGE_PATH=$ROS_PACKAGE_PATH"',
            'echo "CMAKE_PREFIX_PATH=$CMAKE_PREFIX_PATH"',
            'echo "LD_LIBRARY_PATH=${LD_LIBRARY_PATH:-}"',
            'echo "PACKAGE_DIR=$(rospack find %s)"' % PKG,
            "exec roslaunch -p %d %s dock.launch scenario:=static real_time_factor:=0 "
            "result_file:='%s' output:=screen" % (port, PKG, result),
        ])
        env = {"PATH": "/usr/bin:/bin:/usr/sbin:/sbin", "HOME": home, "LANG": "C.UTF-8",
               "ROS_HOME": os.path.join(home, ".ros"),
               "ROS_MASTER_URI": "http://localhost:%d" % port}
        unshare = ["unshare", "--mount", "--propagation", "private"]
        if os.geteuid() != 0:
            unshare[1:1] = ["--user", "--map-root-user"]
        cmd = unshare + ["/bin/bash", "-c", script]
        if not lock_held_by_caller():
            cmd = ["flock", LOCK] + cmd
        log_path = os.path.join(out_dir, "roslaunch.log")
        with open(log_path, "w") as log:
            proc = subprocess.Popen(cmd, env=env, stdout=log, stderr=subprocess.STDOUT,
                                    start_new_session=True)
            try:
                rc = proc.wait(timeout=RUN_LIMIT_S)
            except subprocess.TimeoutExpired:
                rc = "timeout after %d s" % RUN_LIMIT_S
                os.killpg(proc.pid, signal.SIGTERM)
                try:
                    proc.wait(timeout=20)
                except subprocess.TimeoutExpired:
                    os.killpg(proc.pid, signal.SIGKILL)
                    proc.wait()
        with open(log_path) as f:
            log_text = f.read()
        tail = log_text[-4000:]
        lines = dict(l.split("=", 1) for l in log_text.splitlines()
                     if l.split("=", 1)[0] in ("ROS_PACKAGE_PATH", "CMAKE_PREFIX_PATH",
                                               "LD_LIBRARY_PATH", "PACKAGE_DIR"))
        self.assertIn("PACKAGE_DIR", lines, "the environment of the install space was not set up "
                      "(rc %s):\n%s" % (rc, tail))
        self.assertEqual(lines["PACKAGE_DIR"], os.path.join(self.install, "share", PKG), tail)
        for var in ("ROS_PACKAGE_PATH", "CMAKE_PREFIX_PATH", "LD_LIBRARY_PATH"):
            for entry in filter(None, lines[var].split(":")):
                for h in hidden:
                    self.assertFalse(os.path.realpath(entry).startswith(h + os.sep) or
                                     os.path.realpath(entry) == h,
                                     "%s has %s, inside %s" % (var, entry, h))
        self.assertTrue(os.path.exists(result), "no result file %s (roslaunch rc %s):\n%s"
                        % (result, rc, tail))
        with open(result) as f:
            r = json.load(f)
        self.assertTrue(r["docked"], "static scenario did not dock from the install space: %s"
                        % json.dumps(r)[:2000])
        self.assertTrue(os.path.exists(result[:-5] + ".csv"), "no CSV beside the result")


if __name__ == "__main__":
    if "--text" in sys.argv:
        unittest.main(argv=[sys.argv[0], "-v"])
    else:
        import rosunit
        rosunit.unitrun(PKG, "install_space", InstallSpaceTest, sys.argv)
