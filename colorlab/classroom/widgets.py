"""Interactive tools for JupyterLab (ipywidgets 8): the HSV tuner, the calibrator, a sim player.

ipywidgets is imported only when a tool is built, so the library stays numpy + OpenCV. All the
computing lives in plain functions (`tuner_views`, `calibration_views`) that tests and the
benchmark call directly; the widgets only wire sliders to them.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import cv2
import numpy as np

from ..blobs import Blob, clean_mask, largest_blob
from ..calibrate import range_from_roi
from ..color import HUE_MAX, PRESETS, HSVRange, color_mask, to_hsv
from ..config import FollowerConfig
from .lang import say

__all__ = [
    "calibration_views", "Calibrator", "DISPLAY_WIDTH", "draw_blob", "HSVTuner", "hue_strip",
    "mask_note", "params_for", "pixel_readout", "SimPlayer", "tuner_views", "write_params", "zoom",
]

DISPLAY_WIDTH = 320


def _encode(img: np.ndarray, fmt: str = "jpeg") -> bytes:
    ok, buf = cv2.imencode(".jpg" if fmt == "jpeg" else ".png", img,
                           [cv2.IMWRITE_JPEG_QUALITY, 85] if fmt == "jpeg" else [])
    if not ok:  # pragma: no cover - OpenCV can always encode uint8 images
        raise ValueError("could not encode the image")
    return buf.tobytes()


def _small(img: np.ndarray, width: int = DISPLAY_WIDTH) -> np.ndarray:
    h, w = img.shape[:2]
    if w <= width:
        return img
    return cv2.resize(img, (width, round(h * width / w)), interpolation=cv2.INTER_AREA)


def draw_blob(bgr: np.ndarray, blob: Blob | None, bbox_centre: bool = False) -> np.ndarray:
    """The frame with the chosen blob's contour, box and centroid (red dot) drawn on it; with
    bbox_centre, the box's centre as a green cross too."""
    out = bgr.copy()
    if blob is not None:
        x, y, w, h = blob.bbox
        cv2.drawContours(out, [blob.contour], -1, (255, 0, 255), 2)
        cv2.rectangle(out, (x, y), (x + w, y + h), (0, 255, 0), 2)
        if bbox_centre:
            cv2.drawMarker(out, (round(x + w / 2), round(y + h / 2)), (0, 255, 0), cv2.MARKER_CROSS, 14, 2)
        cv2.circle(out, (blob.cx, blob.cy), 4 if bbox_centre else 6, (0, 0, 255), -1)
    return out


def zoom(img: np.ndarray, box: tuple[int, int, int, int], scale: int = 3, margin: int = 12) -> np.ndarray:
    """The part of img around box, enlarged with nearest-neighbour pixels (they stay visible)."""
    x, y, w, h = box
    y0, x0 = max(0, y - margin), max(0, x - margin)
    crop = img[y0:y + h + margin, x0:x + w + margin]
    return cv2.resize(crop, None, fx=scale, fy=scale, interpolation=cv2.INTER_NEAREST)


def pixel_readout(bgr: np.ndarray, x: int, y: int, rng: HSVRange | None = None,
                  lang: str | None = None) -> str:
    """What a click on pixel (x, y) tells: its B, G, R and its H, S, V, and whether rng keeps it."""
    h, w = bgr.shape[:2]
    if not (0 <= x < w and 0 <= y < h):
        return say(f"({x}, {y}) is outside the {w}x{h} image", f"({x}, {y})는 {w}x{h} 이미지 밖입니다", lang)
    b, g, r = (int(v) for v in bgr[y, x])
    hh, ss, vv = (int(v) for v in to_hsv(bgr[y:y + 1, x:x + 1])[0, 0])
    text = f"(x={x}, y={y}): BGR ({b}, {g}, {r}) → HSV ({hh}, {ss}, {vv})"
    if rng is not None:
        inside = rng.contains(hh, ss, vv)
        text += say(" - inside the range" if inside else " - outside the range",
                    " - 범위 안 (마스크에 흰색)" if inside else " - 범위 밖 (마스크에 검은색)", lang)
    return text


def mask_note(mask: np.ndarray) -> str:
    """The mask's size in pixels and as a share of the frame (one decimal: 2,772 px is 0.9 %)."""
    n = int(np.count_nonzero(mask))
    return f"{n:,} px ({100 * n / mask.size:.1f} %)"


def tuner_views(bgr: np.ndarray, rng: HSVRange, min_area: float = 800,
                clean: bool = True) -> tuple[np.ndarray, np.ndarray, Blob | None]:
    """What the tuner shows for one slider position: (mask, frame with the chosen blob, blob)."""
    mask = color_mask(to_hsv(bgr), rng)
    if clean:
        mask = clean_mask(mask)
    blob = largest_blob(mask, min_area)
    return mask, draw_blob(bgr, blob), blob


def hue_strip(rng: HSVRange, width: int = 360, height: int = 18) -> np.ndarray:
    """A bar of all 180 hues with the selected ones bright and the rest dimmed: wrap is visible."""
    hues = np.linspace(0, HUE_MAX, width).round().astype(np.uint8)
    hsv = np.stack([np.tile(hues, (height, 1)), np.full((height, width), 255, np.uint8),
                    np.full((height, width), 255, np.uint8)], axis=-1)
    strip = cv2.cvtColor(hsv, cv2.COLOR_HSV2BGR)
    inside = np.array([rng.contains(int(h), rng.lower[1], rng.lower[2]) for h in hues])
    strip[:, ~inside] = (strip[:, ~inside] * 0.25).astype(np.uint8)
    return strip


def calibration_views(bgr: np.ndarray, box: tuple[int, int, int, int],
                      others: Sequence[np.ndarray] = ()) -> tuple[HSVRange, np.ndarray, list[np.ndarray]]:
    """range_from_roi for the box, the frame with the box drawn, and the range's mask on others."""
    rng = range_from_roi(bgr, box)
    x, y, w, h = box
    shown = bgr.copy()
    cv2.rectangle(shown, (x, y), (x + w, y + h), (0, 255, 255), 2)
    masks = [clean_mask(color_mask(to_hsv(o), rng)) for o in others]
    return rng, shown, masks


def params_for(rng: HSVRange, base: FollowerConfig | None = None) -> FollowerConfig:
    """A config that follows a calibrated range (target_color 'custom')."""
    return (base or FollowerConfig()).replace(target_color="custom", custom_hsv_lower=rng.lower,
                                              custom_hsv_upper=rng.upper)


def write_params(rng: HSVRange | None, path: str | Path, base: FollowerConfig | None = None) -> Path:
    """Write a params.yaml the node accepts: `ros2 run ... --ros-args --params-file PATH`."""
    if not isinstance(rng, HSVRange):
        raise ValueError(say("no HSV range to write: the calibrator's box is not on the object "
                             "(its note says why); move the box onto the object and run this cell again",
                             "저장할 HSV 범위가 없습니다: 보정기의 "
                             "상자가 물체 위에 있지 않습니다(안내 문구에 "
                             "이유가 있습니다). 상자를 물체 위로 옮긴 뒤 이 셀을 다시 실행하십시오"))
    p = Path(path)
    p.write_text("# Written by the colorlab calibrator. Hue is OpenCV's 0-179.\n"
                 + params_for(rng, base).to_params_yaml())
    return p


def _widgets():
    try:
        import ipywidgets
    except ImportError:  # pragma: no cover - depends on the environment
        raise ImportError("the widgets need the 'lab' extra (ipywidgets); run ./kit lab") from None
    return ipywidgets


def _range_of(spec: str | HSVRange) -> HSVRange:
    """One HSVRange for a preset (red's two bands become the one range that wraps through 0)."""
    if isinstance(spec, HSVRange):
        return spec
    bands = PRESETS[spec]
    if len(bands) == 1:
        return bands[0]
    lo = max(bands, key=lambda r: r.lower[0])           # the band that starts high (170)
    hi = min(bands, key=lambda r: r.lower[0])           # the band that starts at 0
    return HSVRange((lo.lower[0], lo.lower[1], lo.lower[2]), (hi.upper[0], hi.upper[1], hi.upper[2]))


class HSVTuner:
    """Six sliders (hue 0-179, wrap shown plainly), the mask and the chosen blob, live.

    >>> from colorlab.world.scene import ball_scene, render
    >>> t = HSVTuner({"ball": render(ball_scene("red", 0.8, 0.0)).image})   # doctest: +SKIP
    >>> t.show()                                                            # doctest: +SKIP
    """

    def __init__(self, images: Mapping[str, np.ndarray], color: str | HSVRange = "red",
                 min_area: float = 800) -> None:
        w = _widgets()
        if not images:
            raise ValueError("HSVTuner needs at least one image")
        self.images = dict(images)
        self.min_area = min_area
        rng = _range_of(color)
        self.last_blob: Blob | None = None

        def slider(name, value, top, cls):
            s = w.IntSlider(value=value, min=0, max=top, description=name, continuous_update=True,
                            layout=w.Layout(width="420px"))
            s.add_class(cls)
            return s

        self.h_lo = slider("hue low", rng.lower[0], HUE_MAX, "colorlab-h-lo")
        self.h_hi = slider("hue high", min(rng.upper[0], HUE_MAX), HUE_MAX, "colorlab-h-hi")
        self.s_lo = slider("sat low", rng.lower[1], 255, "colorlab-s-lo")
        self.s_hi = slider("sat high", rng.upper[1], 255, "colorlab-s-hi")
        self.v_lo = slider("val low", rng.lower[2], 255, "colorlab-v-lo")
        self.v_hi = slider("val high", rng.upper[2], 255, "colorlab-v-hi")
        self.sliders = [self.h_lo, self.h_hi, self.s_lo, self.s_hi, self.v_lo, self.v_hi]
        self.choice = w.Dropdown(options=list(self.images), description="image")
        self.preset = w.Dropdown(options=["(keep)", *PRESETS], description="preset")
        self.upload = w.FileUpload(accept="image/*", multiple=False, description="upload")
        self.note = w.HTML()
        self.strip = w.Image(format="png", layout=w.Layout(width="360px", height="18px"))
        self.frame_view = w.Image(format="jpeg")
        self.frame_view.add_class("colorlab-frame")
        self.mask_view = w.Image(format="png")
        self.mask_view.add_class("colorlab-mask")
        self.copy_button = w.Button(description="copy as HSVRange", icon="copy")
        self.copy_text = w.Text(layout=w.Layout(width="420px"))
        self.copy_text.add_class("colorlab-range")
        self.pixel = w.HTML(say("Click the picture to read a pixel's HSV.",
                                "사진을 클릭하면 그 픽셀의 HSV 값을 읽을 수 있습니다."))
        self.pixel.add_class("colorlab-pixel")
        self._shown_scale = 1.0
        self._events = None
        try:                                  # clicks need ipyevents (the lab extra has it)
            from ipyevents import Event

            self._events = Event(source=self.frame_view, watched_events=["click"])
            self._events.on_dom_event(self._clicked)
        except ImportError:  # pragma: no cover - depends on the environment
            pass
        for s in self.sliders:
            s.observe(lambda _: self.update(), names="value")
        self.choice.observe(lambda _: self.update(), names="value")
        self.preset.observe(self._load_preset, names="value")
        self.upload.observe(self._uploaded, names="value")
        self.copy_button.on_click(lambda _: self._copy())
        self.update()

    @property
    def range(self) -> HSVRange:
        s_lo, s_hi = sorted((self.s_lo.value, self.s_hi.value))
        v_lo, v_hi = sorted((self.v_lo.value, self.v_hi.value))
        return HSVRange((self.h_lo.value, s_lo, v_lo), (self.h_hi.value, s_hi, v_hi))

    def update(self) -> None:
        rng = self.range
        img = self.images[self.choice.value]
        mask, shown, blob = tuner_views(img, rng, self.min_area)
        self.last_blob = blob
        small = _small(shown)
        self._shown_scale = img.shape[1] / small.shape[1]
        self.frame_view.value = _encode(small)
        self.mask_view.value = _encode(_small(mask), "png")
        self.strip.value = _encode(hue_strip(rng), "png")
        lo, hi = rng.lower[0], rng.upper[0]
        wrap = say(f"<b>wraps through 0</b>: hue &ge; {lo} or &le; {hi}" if rng.wraps
                   else f"hue {lo} to {hi}",
                   f"<b>0을 지나 한 바퀴 돕니다 (wraps through 0)</b>: 색상 &ge; {lo} 또는 &le; {hi}"
                   if rng.wraps else f"색상 {lo}~{hi}")
        area = mask_note(mask)
        found = (say(f"blob area {blob.area:,.0f} px, centroid ({blob.cx}, {blob.cy})",
                     f"가장 큰 영역의 면적 {blob.area:,.0f} px, 중심점 ({blob.cx}, {blob.cy})") if blob
                 else say(f"no blob of at least min_area={self.min_area:.0f} px",
                          f"min_area={self.min_area:.0f} px 이상인 영역이 없습니다"))
        flood = np.count_nonzero(mask) > 0.25 * mask.size
        warn = say(" <b>More than a quarter of the frame is white: the floor or the wall has joined the "
                   "mask; narrow the range.</b>",
                   " <b>화면의 4분의 1 이상이 흰색입니다: 바닥이나 "
                   "벽이 마스크에 들어왔으니 범위를 좁히십시오.</b>"
                   ) if flood else ""
        self.note.value = say(f"OpenCV hue is 0-179. {wrap}. Mask (after noise removal): {area} "
                              "of the frame. "
                              f"{found}.{warn}",
                              f"OpenCV의 색상(H)은 0-179입니다. {wrap}. "
                              f"마스크(노이즈 제거 후): 화면의 {area}. "
                              f"{found}.{warn}")

    def read_pixel(self, x: int, y: int) -> str:
        """Show (and return) the HSV of pixel (x, y) of the full-size current image."""
        self.pixel.value = pixel_readout(self.images[self.choice.value], x, y, self.range)
        return self.pixel.value

    def _clicked(self, event: dict) -> None:
        # ipyevents gives dataX/dataY in the shown picture's pixels; the picture is shrunk to 320
        x, y = event.get("dataX"), event.get("dataY")
        if x is None or y is None:
            return
        self.read_pixel(int(x * self._shown_scale), int(y * self._shown_scale))

    def _copy(self) -> None:
        r = self.range
        self.copy_text.value = f"HSVRange({r.lower}, {r.upper})"

    def _load_preset(self, change) -> None:
        if change["new"] == "(keep)":
            return
        r = _range_of(change["new"])
        values = [r.lower[0], min(r.upper[0], HUE_MAX), r.lower[1], r.upper[1], r.lower[2], r.upper[2]]
        for s, v in zip(self.sliders, values, strict=True):
            s.value = v
        self.update()

    def _uploaded(self, change) -> None:
        files = change["new"]
        if not files:
            return
        f = files[0]
        img = cv2.imdecode(np.frombuffer(bytes(f["content"]), np.uint8), cv2.IMREAD_COLOR)
        if img is None:
            self.note.value = f"<b>{f['name']}</b>: not an image OpenCV can read"
            return
        self.images[f["name"]] = img
        self.choice.options = list(self.images)
        self.choice.value = f["name"]

    def show(self):
        w = _widgets()
        return w.VBox([
            w.HBox([self.choice, self.preset, self.upload]),
            *self.sliders[:2], self.strip, *self.sliders[2:], self.note,
            w.HBox([self.frame_view, self.mask_view]), self.pixel,
            w.HBox([self.copy_button, self.copy_text]),
        ])

    def _ipython_display_(self):  # pragma: no cover - only in a notebook
        from IPython.display import display

        display(self.show())


class Calibrator:
    """Type (or slide) a box around the object; get range_from_roi's range, see it on other frames,
    and write a params.yaml for the node."""

    def __init__(self, image: np.ndarray, others: Sequence[np.ndarray] = (),
                 box: tuple[int, int, int, int] | None = None, path: str | Path = "my_params.yaml"):
        w = _widgets()
        self.image = image
        self.others = list(others)
        h, wd = image.shape[:2]
        x, y, bw, bh = box or (wd // 3, h // 3, wd // 3, h // 3)
        self.x = w.IntSlider(value=x, min=0, max=wd - 2, description="box x")
        self.y = w.IntSlider(value=y, min=0, max=h - 2, description="box y")
        self.w = w.IntSlider(value=bw, min=2, max=wd, description="box w")
        self.h = w.IntSlider(value=bh, min=2, max=h, description="box h")
        self.other = w.IntSlider(value=0, min=0, max=max(0, len(self.others) - 1), description="other frame")
        self.path = w.Text(value=str(path), description="params.yaml")
        self.save = w.Button(description="write params.yaml", icon="save")
        self.frame_view = w.Image(format="jpeg")
        self.mask_view = w.Image(format="png")
        self.note = w.HTML()
        self.range: HSVRange | None = None
        for s in (self.x, self.y, self.w, self.h, self.other):
            s.observe(lambda _: self.update(), names="value")
        self.save.on_click(lambda _: self._save())
        self.update()

    @property
    def box(self) -> tuple[int, int, int, int]:
        return self.x.value, self.y.value, self.w.value, self.h.value

    def update(self) -> None:
        try:
            rng, shown, masks = calibration_views(self.image, self.box, self.others)
        except ValueError as exc:
            # keep the picture honest: draw the box where it now is (red), blank the preview
            self.range = None
            x, y, bw, bh = self.box
            shown = self.image.copy()
            cv2.rectangle(shown, (x, y), (x + bw, y + bh), (0, 0, 255), 2)
            self.frame_view.value = _encode(_small(shown))
            self.mask_view.value = _encode(_small(np.zeros(self.image.shape[:2], np.uint8)), "png")
            self.note.value = say(f"<b>cannot calibrate:</b> {exc}. Move the box onto the object.",
                                  f"<b>보정할 수 없습니다:</b> {exc}. 상자를 물체 위로 옮기십시오.")
            return
        self.range = rng
        self.frame_view.value = _encode(_small(shown))
        if masks:
            self.mask_view.value = _encode(_small(masks[self.other.value]), "png")
        self.note.value = f"range: <code>HSVRange({rng.lower}, {rng.upper})</code>" + (
            " (wraps through hue 0)" if rng.wraps else "")

    def _save(self) -> None:
        if self.range is None:
            self.note.value = "no range to write: fix the box first"
            return
        p = write_params(self.range, self.path.value)
        self.note.value = f"wrote <code>{p}</code>: ros2 run color_follower color_follower_node " \
                          f"--ros-args --params-file {p}"

    def show(self):
        w = _widgets()
        return w.VBox([self.x, self.y, self.w, self.h, self.note,
                       w.HBox([self.frame_view, w.VBox([self.other, self.mask_view])]),
                       w.HBox([self.path, self.save])])

    def _ipython_display_(self):  # pragma: no cover - only in a notebook
        from IPython.display import display

        display(self.show())


class SimPlayer:
    """Step through a simulator run's kept frames: camera view with the overlay, and the numbers."""

    def __init__(self, result) -> None:
        w = _widgets()
        self.frames = [f for f in result.log if f.image is not None]
        if not self.frames:
            raise ValueError("this run kept no frames: simulate(..., keep_frames=3)")
        self.slider = w.IntSlider(value=0, min=0, max=len(self.frames) - 1, description="frame")
        self.play = w.Play(value=0, min=0, max=len(self.frames) - 1, interval=100)
        w.jslink((self.play, "value"), (self.slider, "value"))
        self.view = w.Image(format="jpeg")
        self.note = w.HTML()
        self.slider.observe(lambda _: self.update(), names="value")
        self.update()

    def update(self) -> None:
        f = self.frames[self.slider.value]
        self.view.value = _encode(f.image)
        self.note.value = (f"t = {f.t:.2f} s, {f.reason}, linear.x {f.command.linear_x:.2f} m/s, "
                           f"angular.z {f.command.angular_z:+.2f} rad/s, distance {f.distance_m:.2f} m")

    def show(self):
        w = _widgets()
        return w.VBox([w.HBox([self.play, self.slider]), self.view, self.note])

    def _ipython_display_(self):  # pragma: no cover - only in a notebook
        from IPython.display import display

        display(self.show())
