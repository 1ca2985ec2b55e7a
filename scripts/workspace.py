"""The catkin workspace of the checkout, for the scripts that need its ROS environment (imported
by scripts/screenshot and scripts/make_figures; scripts/main, run_scenario and test source it in
bash): a script run from a fresh shell sources <checkout>/.ws/devel/setup.bash itself, as
scripts/main does, and says what to build when it is not there."""
import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.realpath(__file__)))
_MARK = "AUV_DOCKING_WS_SOURCED"


def setup_bash(ws=None):
    return os.path.join(ws or os.path.join(ROOT, ".ws"), "devel", "setup.bash")


def ensure_sourced(argv=None, ws=None):
    """Re-run this script under `source WS/devel/setup.bash` (once; WS defaults to .ws of the
    checkout) so that roslaunch, rviz and the package's nodes and plugin are found. Exits with
    a one-line message when the workspace is not built and no ROS workspace is sourced."""
    setup = setup_bash(ws)
    if os.environ.get(_MARK) == setup:
        return
    if not os.path.isfile(setup):
        if os.environ.get("ROS_PACKAGE_PATH"):
            return  # another workspace (an install space) sourced by hand
        sys.exit("%s: %s not found: build the workspace with scripts/setup, or source the "
                 "setup.bash of a workspace that holds auv_docking"
                 % (os.path.basename(sys.argv[0]), setup))
    argv = list(sys.argv if argv is None else argv)
    env = dict(os.environ)
    env[_MARK] = setup
    script = os.path.realpath(argv[0])
    # setup.bash reads the positional parameters of the shell that sources it: none.
    os.execvpe("bash", ["bash", "-c", 'setup="$0"; args=("$@"); set --; source "$setup" && '
                        'exec "${args[@]}"', setup, sys.executable, script] + argv[1:], env)
