"""dlc_ros.ros.lean_executor.LeanExecutor runs what rclpy's SingleThreadedExecutor runs."""

import threading
import time

import pytest
import rclpy
from rclpy.context import Context
from rclpy.qos import QoSProfile, ReliabilityPolicy
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import Trigger

from dlc_ros.ros.executors import make_executor
from dlc_ros.ros.qos import incompatible_qos_callbacks
from harness import wait_for


@pytest.fixture
def lean(ros_domain):
    """Return (context, LeanExecutor spinning in a thread)."""
    ctx = Context()
    rclpy.init(context=ctx, domain_id=ros_domain)
    ex = make_executor('lean', context=ctx)
    stop = threading.Event()
    errors = []

    def spin():
        while not stop.is_set() and ctx.ok():
            try:
                ex.spin_once(timeout_sec=0.05)
            except Exception as exc:  # noqa: BLE001 - reported by the test
                errors.append(exc)
                return
    thread = threading.Thread(target=spin, daemon=True)
    thread.start()
    try:
        yield ctx, ex, errors
    finally:
        stop.set()
        thread.join(timeout=5.0)
        ex.shutdown(timeout_sec=1.0)
        rclpy.try_shutdown(context=ctx)
    assert not errors, errors


def _node(ctx, ex, name):
    node = rclpy.create_node(name, context=ctx)
    ex.add_node(node)
    return node


@pytest.mark.ros
def test_messages_timers_and_info_callbacks(lean):
    ctx, ex, _ = lean
    node = _node(ctx, ex, 'lean_a')
    got, infos, ticks = [], [], []
    node.create_subscription(Float64MultiArray, '/lean/a', lambda m: got.append(m.data[0]), 10)
    node.create_subscription(Float64MultiArray, '/lean/a',
                             lambda m, info: infos.append(info), 10)
    node.create_timer(0.01, lambda: ticks.append(1))
    pub = node.create_publisher(Float64MultiArray, '/lean/a', 10)
    wait_for(lambda: pub.get_subscription_count() == 2, 10.0, 'the subscriptions to match')
    for i in range(20):
        pub.publish(Float64MultiArray(data=[float(i)]))
        time.sleep(0.002)
    wait_for(lambda: len(got) == 20 and len(infos) == 20, 10.0, 'all 20 messages')
    assert got == [float(i) for i in range(20)]  # in order, none twice
    assert 'source_timestamp' in infos[0]
    wait_for(lambda: len(ticks) >= 5, 5.0, 'the timer')


@pytest.mark.ros
def test_entities_added_and_destroyed_while_spinning(lean):
    ctx, ex, _ = lean
    node = _node(ctx, ex, 'lean_b')
    pub = node.create_publisher(Float64MultiArray, '/lean/b', 10)
    time.sleep(0.2)  # the executor waits on the node as it was
    got = []
    sub = node.create_subscription(Float64MultiArray, '/lean/b', lambda m: got.append(1), 10)
    wait_for(lambda: pub.get_subscription_count() == 1, 10.0, 'the new subscription')
    pub.publish(Float64MultiArray(data=[1.0]))
    wait_for(lambda: got, 5.0, 'a message on a subscription created while spinning')
    node.destroy_subscription(sub)
    pub.publish(Float64MultiArray(data=[2.0]))
    time.sleep(0.2)
    assert got == [1]
    other = []
    node.create_subscription(Float64MultiArray, '/lean/b', lambda m: other.append(1), 10)
    wait_for(lambda: pub.get_subscription_count() == 1, 10.0, 'the third subscription')
    pub.publish(Float64MultiArray(data=[3.0]))
    wait_for(lambda: other, 5.0, 'the executor still running after a destroy')


@pytest.mark.ros
def test_service_and_future(lean):
    ctx, ex, _ = lean
    server = _node(ctx, ex, 'lean_server')
    server.create_service(Trigger, '/lean/trigger',
                          lambda req, resp: setattr(resp, 'success', True) or resp)
    client_node = rclpy.create_node('lean_client', context=ctx)
    client = client_node.create_client(Trigger, '/lean/trigger')
    assert client.wait_for_service(timeout_sec=10.0)
    other = make_executor('lean', context=ctx)
    other.add_node(client_node)
    future = client.call_async(Trigger.Request())
    other.spin_until_future_complete(future, timeout_sec=10.0)
    assert future.done() and future.result().success
    other.shutdown(timeout_sec=1.0)
    client_node.destroy_node()


@pytest.mark.ros
def test_coroutine_callback_and_task(lean):
    ctx, ex, _ = lean
    node = _node(ctx, ex, 'lean_c')
    got = []

    async def on_msg(msg):
        got.append(msg.data[0])
    node.create_subscription(Float64MultiArray, '/lean/c', on_msg, 10)
    pub = node.create_publisher(Float64MultiArray, '/lean/c', 10)
    wait_for(lambda: pub.get_subscription_count() == 1, 10.0, 'the subscription')
    pub.publish(Float64MultiArray(data=[7.0]))
    wait_for(lambda: got == [7.0], 5.0, 'the coroutine callback')
    task = ex.create_task(lambda: 42)
    wait_for(task.done, 5.0, 'a task created from outside')
    assert task.result() == 42


@pytest.mark.ros
def test_qos_events_still_delivered(lean):
    ctx, ex, _ = lean
    node = _node(ctx, ex, 'lean_d')
    events = []
    reliable = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
    node.create_subscription(
        Float64MultiArray, '/lean/d', lambda m: None, reliable,
        event_callbacks=incompatible_qos_callbacks(
            node, '/lean/d', reliable, lambda policy, text, count: events.append(policy)))
    node.create_publisher(Float64MultiArray, '/lean/d',
                          QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT))
    wait_for(lambda: events, 10.0, 'the incompatible-QoS event')
    assert events[0] == 'RELIABILITY'


@pytest.mark.ros
def test_shutdown_wakes_a_blocking_spin(ros_domain):
    ctx = Context()
    rclpy.init(context=ctx, domain_id=ros_domain)
    ex = make_executor('lean', context=ctx)
    node = rclpy.create_node('lean_e', context=ctx)
    ex.add_node(node)
    done = threading.Event()

    def spin():
        try:
            ex.spin()
        except Exception:  # noqa: BLE001 - ExternalShutdownException is the normal end
            pass
        done.set()
    threading.Thread(target=spin, daemon=True).start()
    time.sleep(0.3)
    rclpy.try_shutdown(context=ctx)
    assert done.wait(5.0), 'spin() did not return after the context shut down'
    node.destroy_node()


@pytest.mark.ros
def test_services_are_served_while_messages_keep_the_executor_busy(lean):
    # the waits of a busy loop leave the services out for at most SERVICE_POLL_PERIOD
    ctx, ex, _ = lean
    node = _node(ctx, ex, 'lean_g')
    got = []
    node.create_subscription(Float64MultiArray, '/lean/g', lambda m: got.append(1), 10)
    node.create_service(Trigger, '/lean/g_trigger',
                        lambda req, resp: setattr(resp, 'success', True) or resp)
    pub = node.create_publisher(Float64MultiArray, '/lean/g', 10)
    client_node = rclpy.create_node('lean_g_client', context=ctx)
    client = client_node.create_client(Trigger, '/lean/g_trigger')
    assert client.wait_for_service(timeout_sec=10.0)
    wait_for(lambda: pub.get_subscription_count() == 1, 10.0, 'the subscription')
    other = make_executor('lean', context=ctx)
    other.add_node(client_node)
    stop = threading.Event()

    def flood():
        while not stop.is_set():
            pub.publish(Float64MultiArray(data=[1.0]))
            time.sleep(0.0005)
    thread = threading.Thread(target=flood, daemon=True)
    thread.start()
    try:
        for _ in range(5):
            future = client.call_async(Trigger.Request())
            other.spin_until_future_complete(future, timeout_sec=10.0)
            assert future.done() and future.result().success
    finally:
        stop.set()
        thread.join(timeout=5.0)
        other.shutdown(timeout_sec=1.0)
        client_node.destroy_node()
    assert got
