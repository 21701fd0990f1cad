"""Helpers for the sim node tests: drive the node in lockstep over real topics."""

from geometry_msgs.msg import PoseStamped
from harness import Collector, wait_for
from rclpy.parameter import Parameter
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from sim_bridge.sim_node import COMMAND_TOPIC, SimNode

PERIOD_NS = 2_000_000


def stamp_ns(msg):
    """Return a header stamp as integer nanoseconds."""
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


class LockstepDriver:
    """A probe that answers each published state with the next command."""

    def __init__(self, ros, name='driver'):
        self.probe = ros.node(name)
        self.states, self.poses, self.jacobians = Collector(), Collector(), Collector()
        self.probe.create_subscription(JointState, '/joint_states', self.states,
                                       qos_profile_sensor_data)
        self.probe.create_subscription(PoseStamped, '/tcp_pose_broadcaster/pose', self.poses,
                                       qos_profile_sensor_data)
        self.probe.create_subscription(Float64MultiArray, '/sim/jacobian', self.jacobians,
                                       qos_profile_sensor_data)
        self.pub = self.probe.create_publisher(Float64MultiArray, COMMAND_TOPIC, 10)

    def state_at(self, step, timeout=10.0):
        """Wait for the joint state stamped at ``step`` periods and return it."""
        def find():
            for msg in reversed(self.states.all()):
                if stamp_ns(msg) == step * PERIOD_NS:
                    return msg
            return None
        return wait_for(find, timeout, f'joint state of step {step}', period=0.0005)

    def send(self, values):
        """Publish one command (a list of floats, any length)."""
        self.pub.publish(Float64MultiArray(data=[float(v) for v in values]))

    def run(self, commands):
        """Send commands[k] after state k arrived; return the states 0..len(commands)."""
        out = [self.state_at(0)]
        wait_for(lambda: self.pub.get_subscription_count() > 0, 10.0, 'sim command subscriber')
        for k, cmd in enumerate(commands):
            self.send(cmd)
            if k == 0:
                # The sim may match our publisher a little after we matched it:
                # re-send the first command (only) if it was lost in discovery.
                for _ in range(10):
                    try:
                        self.state_at(1, timeout=1.0)
                        break
                    except AssertionError:
                        self.send(cmd)
            out.append(self.state_at(k + 1))
        return out


def lockstep_node(ros, **params):
    """Add a lockstep SimNode (timeout 10 s so slow machines never time out)."""
    overrides = dict(mode='lockstep', lockstep_timeout=10.0, diagnostics_period=0.1)
    overrides.update(params)
    node = SimNode(context=ros.context,
                   parameter_overrides=[Parameter(k, value=v) for k, v in overrides.items()])
    return ros.add(node)
