"""FollowerConfig: every parameter of the follower, with its range and a one-line description.

This table is the single source for the node's parameter declarations, params.yaml, the launch
file's arguments and the notebook sliders. The lecture's nine parameters keep its names and
defaults; the rest are the kit's own and default to the lecture's behaviour.
"""

from __future__ import annotations

import array
import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from .color import HSV_LIMITS, PRESETS, HSVRange, resolve
from .control import MAX_ANGULAR_Z, MAX_LINEAR_X

__all__ = [
    "CAMERA_TOPIC", "COLORS", "DEBUG_MODES", "FLIPS", "FollowerConfig", "launch_overrides",
    "follower_values", "ParamSpec", "READ_ONLY", "read_params_file", "ROS_PARAMS",
]

FLIPS = {"none": None, "horizontal": 1, "vertical": 0, "both": -1}
"""image_flip's names and their cv2.flip codes. The lecture's camera is mounted upside down, so
it turns frames by 180 degrees (code -1, both axes) first; 'none' is for an upright camera."""
CAMERA_TOPIC = "/camera/image_raw"
"""turtlebot3_bringup's camera topic: the lecture's image_topic, and the default of every tool."""
DEBUG_MODES = ("auto", "always", "never")
COLORS = (*PRESETS, "custom")


def _p(default: Any, description: str, *, low: float | None = None, high: float | None = None,
       choices: tuple | None = None, lecture: bool = False) -> Any:
    meta = {"description": description, "low": low, "high": high, "choices": choices,
            "lecture": lecture}
    if isinstance(default, (list, tuple)):
        return field(default=tuple(default), metadata=meta)
    return field(default=default, metadata=meta)


@dataclass(frozen=True)
class ParamSpec:
    """What one FollowerConfig field accepts: kind ('str', 'int', 'float', 'int3'), range, choices."""

    name: str
    kind: str
    default: Any
    description: str
    low: float | None
    high: float | None
    choices: tuple | None
    lecture: bool

    def allowed(self) -> str:
        """The allowed values as a person reads them, e.g. '0.0-0.22' or 'one of red, blue'."""
        if self.choices is not None:
            return "one of " + ", ".join(str(c) for c in self.choices)
        if self.kind == "int3":
            return "three whole numbers (h 0-179, s 0-255, v 0-255)"
        if self.low is not None and self.high is not None:
            return f"{self.low}-{self.high}"
        return "a non-empty text" if self.kind == "str" else "any value"


@dataclass(frozen=True)
class FollowerConfig:
    """Every tunable of the follower. Defaults reproduce the lecture's node exactly.

    >>> FollowerConfig().stop_area
    18000
    >>> FollowerConfig(linear_speed=0.5).validate()
    Traceback (most recent call last):
    ...
    ValueError: linear_speed=0.5 is out of range: allowed 0.0-0.22 (forward speed, m/s)
    """

    # --- the lecture's nine -------------------------------------------------------------------
    image_topic: str = _p(CAMERA_TOPIC, "camera topic to follow", lecture=True)
    cmd_vel_topic: str = _p("/cmd_vel", "velocity command topic", lecture=True)
    target_color: str = _p("red", "color preset to follow, or 'custom' for custom_hsv_*",
                           choices=COLORS, lecture=True)
    linear_speed: float = _p(0.08, "forward speed, m/s", low=0.0, high=MAX_LINEAR_X, lecture=True)
    angular_gain: float = _p(0.004, "turn rate per pixel of error_x, rad/s/px", low=0.0, high=0.05,
                             lecture=True)
    min_area: int = _p(800, "smallest blob accepted as the target, px", low=0, high=2_000_000,
                       lecture=True)
    stop_area: int = _p(18000, "stop when the target's area reaches this, px", low=1,
                        high=2_000_000, lecture=True)
    max_angular_speed: float = _p(0.8, "largest turn rate, rad/s", low=0.0, high=MAX_ANGULAR_Z,
                                  lecture=True)
    image_center_tolerance: int = _p(40, "no turning while |error_x| is at most this, px", low=0,
                                     high=2000, lecture=True)
    # --- the kit's own ------------------------------------------------------------------------
    custom_hsv_lower: tuple = _p((0, 100, 80), "lower (h, s, v) for target_color custom; hue 0-179")
    custom_hsv_upper: tuple = _p((10, 255, 255),
                                 "upper (h, s, v) for target_color custom; a lower h above it wraps")
    image_flip: str = _p("both", "flip before processing; 'both' is the lecture's 180-degree turn",
                         choices=tuple(FLIPS))
    turn_sign: int = _p(1, "1: angular.z = -gain*error_x as in the lecture; -1 reverses it",
                        choices=(1, -1))
    frame_timeout: float = _p(0.5, "stop if no frame arrives for this long, s", low=0.05, high=10.0)
    publish_debug: str = _p("auto", "debug/mask images: auto = only while someone subscribes",
                            choices=DEBUG_MODES)
    debug_scale: float = _p(1.0, "size of the debug/mask images relative to the frame",
                            low=0.1, high=1.0)
    stop_hysteresis: float = _p(0.0, "after arriving, drive again only below stop_area*(1-this)",
                                low=0.0, high=0.5)
    process_scale: float = _p(1.0, "process frames at this fraction of full resolution",
                              low=0.1, high=1.0)
    kernel_size: int = _p(5, "side of the square erode/dilate kernel, px", low=1, high=31)
    erode_iterations: int = _p(1, "erode passes", low=0, high=10)
    dilate_iterations: int = _p(2, "dilate passes", low=0, high=10)

    # ------------------------------------------------------------------------------------------
    @classmethod
    def params(cls) -> list[ParamSpec]:
        """The parameter table, in declaration order."""
        out = []
        for f in dataclasses.fields(cls):
            d = f.default
            kind = ("int3" if isinstance(d, tuple) else "str" if isinstance(d, str)
                    else "int" if isinstance(d, int) else "float")
            m = f.metadata
            out.append(ParamSpec(f.name, kind, d, m["description"], m["low"], m["high"],
                                 m["choices"], m["lecture"]))
        return out

    @classmethod
    def spec(cls, name: str) -> ParamSpec:
        for p in cls.params():
            if p.name == name:
                return p
        raise ValueError(f"unknown parameter {name!r}; known: {', '.join(p.name for p in cls.params())}")

    @classmethod
    def from_mapping(cls, values: Mapping[str, Any]) -> FollowerConfig:
        """A validated config from a dict such as params.yaml's; unknown names are an error."""
        known = {p.name for p in cls.params()}
        unknown = sorted(set(values) - known)
        if unknown:
            raise ValueError(f"unknown parameter(s) {', '.join(unknown)}; known: {', '.join(sorted(known))}")
        specs = {p.name: p for p in cls.params()}
        cfg = cls(**{k: _coerce(specs[k], v) for k, v in values.items()})
        return cfg.validate()

    def replace(self, **changes: Any) -> FollowerConfig:
        """A validated copy with some fields changed."""
        return type(self).from_mapping({**self.as_dict(), **changes})

    def as_dict(self) -> dict[str, Any]:
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}

    def validate(self) -> FollowerConfig:
        """Return self if every field is allowed, else raise ValueError naming the field."""
        for p in self.params():
            _validate_field(p, getattr(self, p.name))
        if self.stop_area <= self.min_area:
            raise ValueError(
                f"stop_area={self.stop_area} must be greater than min_area={self.min_area}: "
                "otherwise the robot could never drive toward a target it accepts"
            )
        if self.target_color == "custom":
            try:
                HSVRange(self.custom_hsv_lower, self.custom_hsv_upper)
            except ValueError as exc:
                raise ValueError(f"custom_hsv_lower/custom_hsv_upper: {exc}") from None
        return self

    def to_params_yaml(self, node_name: str = "color_follower_node") -> str:
        """This config as a ROS 2 parameters file (what `--params-file` and the launch file read).

        >>> print(FollowerConfig().to_params_yaml().splitlines()[3])
            image_topic: "/camera/image_raw"
        """
        lines = [f"{node_name}:", "  ros__parameters:"]
        for p in self.params():
            value = getattr(self, p.name)
            note = " (read at start)" if p.name in READ_ONLY else ""
            lines.append(f"    # {p.description}{note}; allowed: {p.allowed()}")
            lines.append(f"    {p.name}: {_yaml_value(value)}")
        return "\n".join(lines) + "\n"

    def hsv_ranges(self) -> tuple[HSVRange, ...]:
        """The HSV ranges this config follows."""
        if self.target_color == "custom":
            return (HSVRange(self.custom_hsv_lower, self.custom_hsv_upper),)
        return resolve(self.target_color)


READ_ONLY = ("image_topic", "cmd_vel_topic")
"""Parameters the node reads once at start (changing a topic means restarting the node)."""
ROS_PARAMS = ("use_sim_time", "start_type_description_service")
"""Parameters rclpy gives every node (with qos_overrides.*): a params file may set them too."""


def follower_values(values: Mapping[str, Any]) -> dict[str, Any]:
    """`values` without the parameters rclpy itself handles (ROS_PARAMS, qos_overrides.*).

    >>> follower_values({"use_sim_time": True, "stop_area": 12000})
    {'stop_area': 12000}
    """
    return {k: v for k, v in values.items() if k not in ROS_PARAMS and not k.startswith("qos_overrides.")}


def read_params_file(path: str, node_name: str = "color_follower_node") -> dict[str, Any]:
    """The values a ROS 2 parameters file gives this node: its '/**' section, then its own
    (as rclpy applies them). Needs PyYAML, which ROS installs; the library itself does not."""
    import yaml

    try:
        with open(path, encoding="utf-8") as fh:
            doc = yaml.safe_load(fh)
    except OSError as exc:
        raise ValueError(f"params file {path}: {exc.strerror}") from None
    except yaml.YAMLError as exc:
        raise ValueError(f"params file {path} is not valid YAML: {exc}") from None
    if not isinstance(doc, dict):
        raise ValueError(f"params file {path}: expected '{node_name}: ros__parameters: ...' at the top")
    out: dict[str, Any] = {}
    for key in ("/**", node_name, "/" + node_name):
        if key not in doc:
            continue
        section = doc[key]
        params = section.get("ros__parameters") if isinstance(section, dict) else None
        if not isinstance(params, dict):
            raise ValueError(f"params file {path}: '{key}' has no 'ros__parameters' mapping")
        out.update(params)
    return out


def launch_overrides(values: Mapping[str, str], base: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """Typed parameters from launch-argument text; empty text means 'not given' (keep the yaml).

    The overrides are checked together with `base`, the params file's values (read_params_file),
    since that is the config the node will run with: `min_area:=20000` is refused when the file
    sets stop_area 18000, and accepted when it sets 30000.

    >>> launch_overrides({"stop_area": "12000", "target_color": "blue", "linear_speed": ""})
    {'stop_area': 12000, 'target_color': 'blue'}
    >>> launch_overrides({"min_area": "20000"}, base={"stop_area": 30000})
    {'min_area': 20000}
    """
    cast = {"str": str, "int": int, "float": float}
    out: dict[str, Any] = {}
    for name, text in values.items():
        if text == "":
            continue
        spec = FollowerConfig.spec(name)
        try:
            out[name] = cast[spec.kind](text)
        except (KeyError, ValueError):
            raise ValueError(f"{name}:={text!r}: expected {spec.allowed()}") from None
    try:
        start = FollowerConfig.from_mapping(follower_values(base or {}))
    except ValueError as exc:
        raise ValueError(f"the params file: {exc}") from None
    try:
        start.replace(**out)                 # a typo is reported at launch, not as a silent stop
    except ValueError as exc:
        given = ", ".join(f"{k}:={values[k]}" for k in out)
        raise ValueError(f"{given}: {exc}") from None
    return out


def _yaml_value(value: Any) -> str:
    if isinstance(value, str):
        return '"' + value.replace('"', '\\"') + '"'
    if isinstance(value, (tuple, list)):
        return "[" + ", ".join(_yaml_value(v) for v in value) + "]"
    if isinstance(value, float):
        return repr(value)
    return str(value)


def _coerce(p: ParamSpec, value: Any) -> Any:
    """Lists to tuples, 3 to 3.0 for float fields, 800.0 to 800 for int fields; nothing lossy."""
    if isinstance(value, (list, tuple, array.array)) or getattr(value, "ndim", 0) >= 1:
        # lists (yaml), tuples, numpy arrays, and array.array (rclpy's integer arrays)
        items = value.tolist() if hasattr(value, "tolist") else value
        return tuple(_coerce(ParamSpec(p.name, "int", 0, "", None, None, None, False), v)
                     for v in items)
    if isinstance(value, bool):
        return value
    if p.kind == "float" and isinstance(value, int):
        return float(value)
    if p.kind == "int" and isinstance(value, float) and value.is_integer():
        return int(value)
    if p.kind == "int" and hasattr(value, "item") and float(value).is_integer():
        return int(value)                    # numpy integers
    if p.kind == "float" and hasattr(value, "item"):
        return float(value)                  # numpy floats
    return value


def _validate_field(p: ParamSpec, value: Any) -> None:
    where = f"{p.name}={value!r}"
    if p.kind == "int3":
        if (not isinstance(value, (tuple, list)) or len(value) != 3
                or not all(isinstance(v, int) and not isinstance(v, bool) for v in value)):
            raise ValueError(f"{where}: expected {p.allowed()}")
        for v, top in zip(value, HSV_LIMITS, strict=True):
            if not 0 <= v <= top:
                raise ValueError(f"{where}: expected {p.allowed()}")
        return
    if p.kind == "str":
        if not isinstance(value, str) or not value:
            raise ValueError(f"{where}: expected {p.allowed()}")
        if p.choices is not None and value not in p.choices:
            raise ValueError(f"{where} is not allowed: {p.allowed()} ({p.description})")
        return
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"{where}: expected a number ({p.description})")
    if p.kind == "int" and not float(value).is_integer():
        raise ValueError(f"{where}: expected a whole number ({p.description})")
    if not math.isfinite(value):
        raise ValueError(f"{where}: expected a finite number ({p.description})")
    if p.choices is not None:
        if value not in p.choices:
            raise ValueError(f"{where} is not allowed: {p.allowed()} ({p.description})")
        return
    if not p.low <= value <= p.high:
        raise ValueError(f"{where} is out of range: allowed {p.allowed()} ({p.description})")
