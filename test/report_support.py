"""
Synthetic controller runs written as MCAP for the report and replay tests.

:func:`write_run` writes, through the recorder's own sink, the topics the
controller publishes (tracking error, estimated errors, desired position,
learning state with labelled flags, the joint velocity commands: smooth
for joints 0-1, a relay on joint 2 from step n // 2) and the measured pose,
with seeded random values, and returns the arrays it wrote so a test can compute the
expected metrics independently.
"""

import numpy as np
from rclpy.qos import QoSProfile
from rclpy.serialization import serialize_message

from dlc_ros.recording import msgdefs, qos_yaml
from dlc_ros.recording.mcap_sink import McapSink

LABELS = ('weight_norm_0', 'kp', 'damped', 'velocity_scaled')


def _stamped(msg, t):
    sec = int(np.floor(t))
    msg.header.stamp.sec = sec
    msg.header.stamp.nanosec = int(round((t - sec) * 1e9)) % 1_000_000_000
    msg.header.frame_id = 'base'
    return msg


def write_run(path, n=400, dt=0.01, t0=100.0, modules=2, metadata=None, seed=3,
              chunk_size=8192, plain_recorder=False):
    """
    Write a run of ``n`` control steps; return dict of the arrays written.

    ``plain_recorder``: log times are wall-clock-like (a recorder without
    use_sim_time) and the controller's learning_state_stamped is written too.
    """
    from geometry_msgs.msg import PointStamped, PoseStamped, Vector3Stamped
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray, MultiArrayDimension
    rng = np.random.default_rng(seed)
    t = t0 + dt * np.arange(n)
    dx = rng.normal(0.0, 0.001, (n, 3))
    est = {m: rng.normal(0.0, 0.0005 * m, (n, 3)) for m in range(1, modules + 1)}
    xd = np.stack([np.cos(t), np.sin(t), 0.1 * t], axis=1) * 0.1
    flags = rng.random((n, 2)) < 0.2
    cmd = np.zeros((n, 6))
    cmd[:, 0], cmd[:, 1] = 0.1 * np.sin(t), 0.05 * np.cos(2.0 * t)
    cmd[n // 2:, 2] = 0.03 * (-1.0) ** np.arange(n - n // 2)       # a relay
    sink = McapSink(path, chunk_size=chunk_size, flush_period=0.2)
    qos = qos_yaml.profiles_to_yaml([QoSProfile(depth=10)])
    channels = {}
    stamped = [('/dlc_controller/learning_state_stamped', 'sensor_msgs/msg/JointState')]
    for topic, type_name in [
            ('/dlc_controller/tracking_error', 'geometry_msgs/msg/Vector3Stamped'),
            ('/dlc_controller/desired_position', 'geometry_msgs/msg/PointStamped'),
            ('/tcp_pose_broadcaster/pose', 'geometry_msgs/msg/PoseStamped'),
            ('/dlc_controller/learning_state', 'std_msgs/msg/Float64MultiArray'),
            ('/forward_velocity_controller/commands', 'std_msgs/msg/Float64MultiArray')] + [
            (f'/dlc_controller/estimated_error/l{m}', 'geometry_msgs/msg/Vector3Stamped')
            for m in est] + (stamped if plain_recorder else []):
        channels[topic] = sink.add_channel(topic, type_name, msgdefs.full_definition(type_name),
                                           qos)
    if metadata:
        sink.add_metadata('dlc_ros', metadata)
    for i in range(n):
        ns = int(round(t[i] * 1e9)) + (1_765_000_000 * 10 ** 9 if plain_recorder else 0)

        def put(topic, msg):
            sink.put(channels[topic], ns, ns, serialize_message(msg))

        err = _stamped(Vector3Stamped(), t[i])
        err.vector.x, err.vector.y, err.vector.z = (float(v) for v in dx[i])
        put('/dlc_controller/tracking_error', err)
        for m, e in est.items():
            msg = _stamped(Vector3Stamped(), t[i])
            msg.vector.x, msg.vector.y, msg.vector.z = (float(v) for v in e[i])
            put(f'/dlc_controller/estimated_error/l{m}', msg)
        des = _stamped(PointStamped(), t[i])
        des.point.x, des.point.y, des.point.z = (float(v) for v in xd[i])
        put('/dlc_controller/desired_position', des)
        pose = _stamped(PoseStamped(), t[i])
        pose.pose.position.x, pose.pose.position.y, pose.pose.position.z = (
            float(v) for v in xd[i] + dx[i])
        put('/tcp_pose_broadcaster/pose', pose)
        state = Float64MultiArray()
        state.layout.dim = [MultiArrayDimension(label=lb, size=1, stride=1) for lb in LABELS]
        state.data = [1.0, 10.0, float(flags[i, 0]), float(flags[i, 1])]
        put('/dlc_controller/learning_state', state)
        command = Float64MultiArray()
        command.data = [float(v) for v in cmd[i]]
        put('/forward_velocity_controller/commands', command)
        if plain_recorder:
            stamped = _stamped(JointState(name=list(LABELS)), t[i])
            stamped.header.frame_id = ''
            stamped.position = list(state.data)
            put('/dlc_controller/learning_state_stamped', stamped)
    sink.close()
    return {'t': t, 'dx': dx, 'est': est, 'xd': xd, 'damped': flags[:, 0],
            'velocity_scaled': flags[:, 1], 'cmd': cmd}
