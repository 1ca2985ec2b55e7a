"""A docking scene for the RViz display, published without the MPC: both vehicles at the scenario
start (docs/scenarios.md), their FOV pyramids built as the core does ((4.6)-(4.8),
src/model/fov.cpp), predicted paths, TF frames and a docking status. Used by the Xvfb screenshot
test and by `scripts/screenshot --scene`."""
import math

import numpy as np

# docs/model.md#co-visibility: camera at (0.25, 0, 0) in the body frame, looking along +x, IMX322
# half angles.
CAMERA_IN_BODY = np.array([0.25, 0.0, 0.0])
HALF_ANGLE_H = math.radians(40.0)
HALF_ANGLE_V = math.radians(32.0)
# docs/model.md#docked-pose: connectors (x, y, z, yaw) in the body frames.
AUV_CONNECTOR = (0.5, 0.2, 0.0, math.pi)
DS_CONNECTOR = (0.5, -0.2, 0.0, math.pi)
# docs/scenarios.md#start-states: start poses (position, roll/pitch/yaw).
DS_START = (np.array([0.0, 0.0, -2.0]), np.array([0.0, 0.0, 0.0]))
AUV_START = (np.array([3.5, 0.4, -2.3]), np.array([0.0, 0.0, math.pi]))


def rotation(rpy):
    """R = Rz(ψ) Ry(θ) Rx(φ), body to world (docs/model.md#conventions)."""
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return rz @ ry @ rx


def quaternion(rpy):
    """(x, y, z, w) of the ZYX Euler angles."""
    r, p, y = (a / 2.0 for a in rpy)
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return (sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy, cr * cp * cy + sr * sp * sy)


def pyramid(position, rpy, depth):
    """Apex, base vertices at `depth` (order of (4.6): top-right, top-left, bottom-left,
    bottom-right seen from the camera) and unit outward normals (4.7), world frame."""
    R = rotation(rpy)
    apex = position + R @ CAMERA_IN_BODY
    ta, tb = math.tan(HALF_ANGLE_H), math.tan(HALF_ANGLE_V)
    corners = [(1, -ta, tb), (1, ta, tb), (1, ta, -tb), (1, -ta, -tb)]
    vertices = [apex + depth * (R @ np.array(c)) for c in corners]
    normals = []
    for k in range(4):
        n = np.cross(vertices[k] - apex, vertices[(k + 1) % 4] - apex)
        normals.append(n / np.linalg.norm(n))
    return apex, vertices, normals


def margin(apex, normals, point):
    """min_k −n_k · (p − v0) [m]; < 0 outside (fovMargin of the core)."""
    return min(-float(np.dot(n, point - apex)) for n in normals)


def _point(msg, v):
    msg.x, msg.y, msg.z = float(v[0]), float(v[1]), float(v[2])
    return msg


def vehicle_pyramid_msg(vehicle, observed, pose, observed_point, depth):
    from auv_docking.msg import VehicleFovPyramid
    apex, vertices, normals = pyramid(pose[0], pose[1], depth)
    m = VehicleFovPyramid()
    m.vehicle, m.observed, m.depth = vehicle, observed, depth
    _point(m.apex, apex)
    for k in range(4):
        _point(m.vertices[k], vertices[k])
        _point(m.normals[k], normals[k])
    m.margin = margin(apex, normals, observed_point)
    m.violated = m.margin < 0.0
    return m


def fov_msg(stamp, auv_pose=AUV_START, ds_pose=DS_START, depth=2.0, force_auv_violated=False):
    from auv_docking.msg import FovPyramids
    m = FovPyramids()
    m.header.stamp = stamp
    m.header.frame_id = "world"
    m.auv = vehicle_pyramid_msg("auv", "ds", auv_pose, ds_pose[0], depth)
    m.ds = vehicle_pyramid_msg("ds", "auv", ds_pose, auv_pose[0], depth)
    if force_auv_violated:
        m.auv.violated = True
        m.auv.margin = -abs(m.auv.margin)
    m.auv_fov_enabled = True
    m.ds_fov_enabled = True
    return m


def path_msg(stamp, start, end, n=26, sag=0.0):
    """A path of n poses from start to end, bowed sideways by `sag` metres at the middle."""
    from geometry_msgs.msg import PoseStamped
    from nav_msgs.msg import Path
    p = Path()
    p.header.stamp = stamp
    p.header.frame_id = "world"
    for i in range(n):
        s = i / (n - 1.0)
        x = (1 - s) * np.asarray(start) + s * np.asarray(end)
        x = x + np.array([0.0, sag * 4.0 * s * (1 - s), 0.0])
        ps = PoseStamped()
        ps.header = p.header
        _point(ps.pose.position, x)
        ps.pose.orientation.w = 1.0
        p.poses.append(ps)
    return p


def status_msg(stamp, docked):
    from auv_docking.msg import DockingStatus
    s = DockingStatus()
    s.header.stamp = stamp
    s.header.frame_id = "world"
    s.docked = docked
    s.docked_once = docked
    s.docking_time = 2.29 if docked else -1.0
    s.connector_distance = 0.02 if docked else 2.5
    return s


def transforms(stamp, auv_pose=AUV_START, ds_pose=DS_START):
    """world→auv/base_link, world→ds/base_link, and the camera and connector frames."""
    from geometry_msgs.msg import TransformStamped

    def tf(parent, child, xyz, rpy):
        t = TransformStamped()
        t.header.stamp = stamp
        t.header.frame_id = parent
        t.child_frame_id = child
        t.transform.translation.x, t.transform.translation.y, t.transform.translation.z = (
            float(v) for v in xyz)
        q = quaternion(rpy)
        t.transform.rotation.x, t.transform.rotation.y, t.transform.rotation.z, t.transform.rotation.w = q
        return t

    return [
        tf("world", "auv/base_link", auv_pose[0], auv_pose[1]),
        tf("world", "ds/base_link", ds_pose[0], ds_pose[1]),
        tf("auv/base_link", "auv/camera_link", CAMERA_IN_BODY, (0, 0, 0)),
        tf("ds/base_link", "ds/camera_link", CAMERA_IN_BODY, (0, 0, 0)),
        tf("auv/base_link", "auv/connector", AUV_CONNECTOR[:3], (0, 0, AUV_CONNECTOR[3])),
        tf("ds/base_link", "ds/connector", DS_CONNECTOR[:3], (0, 0, DS_CONNECTOR[3])),
    ]


# md5sum of tf2_msgs/TFMessage, the type of /tf_static.
TF_MESSAGE_MD5 = "94810edda583a504dfda3829e70d7eec"


def tf_message_class():
    """tf2_msgs/TFMessage: the installed class, or (without python3-tf2-msgs) the same type built
    by genpy from its definition, checked against the real md5sum."""
    try:
        from tf2_msgs.msg import TFMessage
        return TFMessage
    except ImportError:
        from genpy.dynamic import generate_dynamic
        from geometry_msgs.msg import TransformStamped
        text = ("geometry_msgs/TransformStamped[] transforms\n" + "=" * 80 +
                "\nMSG: geometry_msgs/TransformStamped\n" + TransformStamped._full_text)
        cls = generate_dynamic("tf2_msgs/TFMessage", text)["tf2_msgs/TFMessage"]
        if cls._md5sum != TF_MESSAGE_MD5:
            raise RuntimeError("generated tf2_msgs/TFMessage has md5sum %s, expected %s"
                               % (cls._md5sum, TF_MESSAGE_MD5))
        return cls


class ScenePublisher:
    """Publishes the scene on the topics of mpc_node (src/ros/mpc_ros.cpp) and TF."""

    def __init__(self):
        import rospy
        from auv_docking.msg import DockingStatus, FovPyramids
        from nav_msgs.msg import Path
        self.rospy = rospy
        self.fov = rospy.Publisher("/mpc/fov_pyramids", FovPyramids, queue_size=2, latch=True)
        self.status = rospy.Publisher("/mpc/docking_status", DockingStatus, queue_size=2, latch=True)
        self.paths = [rospy.Publisher(t, Path, queue_size=2, latch=True)
                      for t in ("/mpc/predicted_auv_path", "/mpc/predicted_dp_path",
                                "/mpc/predicted_ds_path")]
        self.tf_message = tf_message_class()
        self.tf = rospy.Publisher("/tf_static", self.tf_message, queue_size=1, latch=True)

    def publish(self, phase):
        """phase: "normal", "violated" (AUV pyramid misses the DS), "docked" or "invalid" (a NaN
        in the AUV pyramid)."""
        stamp = self.rospy.Time.now()
        self.tf.publish(self.tf_message(transforms=transforms(stamp)))
        fov = fov_msg(stamp, force_auv_violated=(phase == "violated"))
        if phase == "invalid":
            fov.auv.apex.x = float("nan")  # the display must reject the whole message
        self.fov.publish(fov)
        self.status.publish(status_msg(stamp, docked=(phase == "docked")))
        # Fig. 6.2: the AUV's optimal path towards the docked pose, the DP and the DS predictions
        # (here a DS sinking by 0.3 m over the horizon, as in the vertical scenario).
        self.paths[0].publish(path_msg(stamp, AUV_START[0], (1.0, 0.0, -2.3), sag=0.25))
        self.paths[1].publish(path_msg(stamp, (1.0, 0.0, -2.0), (1.0, 0.0, -2.3)))
        self.paths[2].publish(path_msg(stamp, DS_START[0], (0.0, 0.0, -2.3)))

    def subscribed(self):
        return self.fov.get_num_connections() > 0
