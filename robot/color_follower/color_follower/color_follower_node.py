"""
The lecture's color follower as a ROS 2 node: thin rclpy glue over colorlab.Follower.

Topics, node name and parameter names are the lecture's. What the node adds is safety: a stop on
every bad frame, a watchdog that stops the robot when frames stop arriving, a stop that is
acknowledged before shutdown on SIGINT and SIGTERM, and debug images only while someone watches.
"""

import json
import math
import signal
import sys
import threading
import time

from colorlab import Command, Follower, FollowerConfig, image_from_msg, image_to_msg_fields
from colorlab import overlay, STOP
from colorlab.config import READ_ONLY
from colorlab.safety import FrameWatchdog
import cv2
from geometry_msgs.msg import Twist
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rcl_interfaces.msg import ParameterType, SetParametersResult
import rclpy
from rclpy.duration import Duration
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from sensor_msgs.msg import Image
from std_msgs.msg import String

DEBUG_TOPIC = '/color_follower/debug_image'
MASK_TOPIC = '/color_follower/mask'
STATUS_TOPIC = '/color_follower/status'
_TYPES = {
    'str': ParameterType.PARAMETER_STRING,
    'int': ParameterType.PARAMETER_INTEGER,
    'float': ParameterType.PARAMETER_DOUBLE,
    'int3': ParameterType.PARAMETER_INTEGER_ARRAY,
}


def descriptor(spec):
    """Describe one FollowerConfig field, with its range for rqt sliders."""
    d = ParameterDescriptor(
        name=spec.name, type=_TYPES[spec.kind],
        description=spec.description, additional_constraints='allowed: ' + spec.allowed(),
        read_only=spec.name in READ_ONLY)
    if spec.choices is None and spec.kind == 'float':
        d.floating_point_range = [FloatingPointRange(
            from_value=float(spec.low), to_value=float(spec.high), step=0.0)]
    elif spec.choices is None and spec.kind == 'int':
        d.integer_range = [IntegerRange(from_value=int(spec.low), to_value=int(spec.high), step=1)]
    return d


def twist(cmd):
    """Convert a colorlab Command (already finite and inside the Burger's limits) to a Twist."""
    msg = Twist()
    msg.linear.x = float(cmd.linear_x)
    msg.angular.z = float(cmd.angular_z)
    return msg


class ColorFollowerNode(Node):
    """Subscribes to camera images, publishes /cmd_vel, and the debug and mask images."""

    def __init__(self):
        super().__init__('color_follower_node')
        for spec in FollowerConfig.params():
            default = list(spec.default) if spec.kind == 'int3' else spec.default
            self.declare_parameter(spec.name, default, descriptor(spec))
        values = {spec.name: self.get_parameter(spec.name).value
                  for spec in FollowerConfig.params()}
        config = FollowerConfig.from_mapping(values)        # invalid start-up values raise here
        self.follower = Follower(config)
        self.watchdog = FrameWatchdog(config.frame_timeout, start=time.monotonic())
        self._stopped_for_timeout = False
        self._last_timeout_stop = 0.0

        # The newest frame is the one that matters: best effort, a queue of one.
        image_qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT,
                               history=HistoryPolicy.KEEP_LAST)
        self.cmd_pub = self.create_publisher(Twist, config.cmd_vel_topic, 10)   # reliable
        self.debug_pub = self.create_publisher(Image, DEBUG_TOPIC, 1)
        self.mask_pub = self.create_publisher(Image, MASK_TOPIC, 1)
        self.image_sub = self.create_subscription(
            Image, config.image_topic, self.on_image, image_qos)
        self.status_pub = self.create_publisher(String, STATUS_TOPIC, 10)
        self.counts = {'frames': 0, 'bad_frames': 0, 'commands': 0, 'stops': 0,
                       'debug_images': 0, 'debug_bytes': 0, 'reason': 'starting'}
        self.add_on_set_parameters_callback(self.on_parameters)
        self.timer = self.create_timer(min(0.05, config.frame_timeout / 4), self.on_timer)
        self.status_timer = self.create_timer(1.0, self.publish_status)
        self.stop()
        self.get_logger().info(f'following {config.target_color} on {config.image_topic}, '
                               f'commands on {config.cmd_vel_topic}')

    # --- commands ---------------------------------------------------------------------------
    def publish(self, cmd):
        self.cmd_pub.publish(twist(cmd))
        self.counts['commands'] += 1
        self.counts['stops'] += cmd.is_stop

    def stop(self):
        self.publish(STOP)

    def stop_and_wait(self, timeout_s=1.0):
        """Publish a zero Twist and wait until every subscriber acknowledged it."""
        self.stop()
        return self.cmd_pub.wait_for_all_acked(Duration(seconds=timeout_s))

    # --- callbacks --------------------------------------------------------------------------
    def on_image(self, msg):
        self.watchdog.frame(time.monotonic())
        self._stopped_for_timeout = False
        self.counts['frames'] += 1
        try:
            frame = image_from_msg(msg)
            step = self.follower.step(frame)
        except ValueError as exc:
            self.stop()
            self.counts['bad_frames'] += 1
            self.counts['reason'] = 'bad frame'
            self.get_logger().error(f'bad frame, stopping: {exc}', throttle_duration_sec=2.0)
            return
        self.counts['reason'] = str(step.reason)
        cmd = step.command
        if not (math.isfinite(cmd.linear_x) and math.isfinite(cmd.angular_z)):
            cmd = STOP                      # Command cannot be NaN; kept as a last line of defence
        self.publish(cmd)
        self.publish_debug(step, msg.header)

    def on_timer(self):
        now = time.monotonic()
        if not self.watchdog.expired(now):
            return
        # stop once at expiry, then once a second while frames stay away
        if not self._stopped_for_timeout or now - self._last_timeout_stop >= 1.0:
            self.stop()
            if not self._stopped_for_timeout:
                self.get_logger().warn(
                    f'no camera frame for {self.watchdog.timeout:.2f} s: stopping',
                    throttle_duration_sec=5.0)
            self._stopped_for_timeout = True
            self._last_timeout_stop = now
            self.counts['reason'] = 'frame timeout'

    def publish_status(self):
        """Publish counters as JSON once a second: what the node did, for people and tests."""
        status = dict(self.counts, target_color=self.follower.config.target_color)
        self.status_pub.publish(String(data=json.dumps(status)))

    def on_parameters(self, params):
        changes = {p.name: p.value for p in params}    # FollowerConfig coerces arrays
        try:
            config = self.follower.config.replace(**changes)
        except ValueError as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        # Applied from the next frame: callbacks run one at a time on this executor.
        self.follower.config = config
        self.watchdog.timeout = config.frame_timeout
        return SetParametersResult(successful=True)

    # --- debug images -----------------------------------------------------------------------
    def wants(self, publisher):
        mode = self.follower.config.publish_debug
        return mode == 'always' or (mode == 'auto' and publisher.get_subscription_count() > 0)

    def publish_debug(self, step, header):
        scale = self.follower.config.debug_scale
        for pub, make, enc in ((self.debug_pub, lambda: overlay(None, step), 'bgr8'),
                               (self.mask_pub, lambda: step.mask, 'mono8')):
            if not self.wants(pub):
                continue
            img = make()
            if scale < 1.0:
                img = cv2.resize(img, None, fx=scale, fy=scale, interpolation=cv2.INTER_AREA)
            out = Image()
            out.header = header
            for key, value in image_to_msg_fields(img, enc).items():
                setattr(out, key, value)
            pub.publish(out)
            self.counts['debug_images'] += 1
            self.counts['debug_bytes'] += len(out.data)


def main(args=None):
    # rclpy's own handlers would shut the context down before we could send the last stop.
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    stop_requested = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop_requested.set())
    try:
        node = ColorFollowerNode()
    except Exception as exc:  # invalid values, wrong types, ranges: all end in a stopped robot
        _emergency_stop(exc)
        rclpy.try_shutdown()
        sys.exit(2)
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    try:
        while rclpy.ok() and not stop_requested.is_set():
            executor.spin_once(timeout_sec=0.05)
    except ExternalShutdownException:
        pass
    finally:
        acked = node.stop_and_wait()
        note = '' if acked else ' (no subscriber acknowledged it)'
        node.get_logger().info('sent the last stop' + note)
        executor.remove_node(node)
        node.destroy_node()
        rclpy.try_shutdown()


def _emergency_stop(exc):
    """Invalid start-up parameters: say why, and still leave the robot stopped."""
    node = Node('color_follower_node')
    node.get_logger().error(f'invalid parameters, not starting: {exc}')
    pub = node.create_publisher(Twist, '/cmd_vel', 10)
    # give discovery up to 2 s to find the robot's base, so the stop is not sent to nobody
    deadline = time.monotonic() + 2.0
    while pub.get_subscription_count() == 0 and time.monotonic() < deadline:
        time.sleep(0.05)
    pub.publish(twist(Command(0.0, 0.0)))
    pub.wait_for_all_acked(Duration(seconds=1.0))
    node.destroy_node()


if __name__ == '__main__':
    main()
