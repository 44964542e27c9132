"""Which language the running notebook speaks, and the few words the kit's pictures and tools say.

A notebook's language is in its metadata (`colorlab.lang`, written by colorlab.tools.i18n); a
kernel started by JupyterLab knows its notebook's path from JPY_SESSION_NAME. COLORLAB_LANG
overrides both. Code cells are the same in every language, so the pictures translate their
labels here, at run time.
"""

from __future__ import annotations

import json
import os
from functools import lru_cache
from pathlib import Path

LANGUAGES = ("en", "ko")

# English label -> Korean, for the titles and axes the kit's plots and tools draw.
KO: dict[str, str] = {
    "BGR shown as RGB (wrong)": "BGR을 RGB로 보여 줌 (틀림)",
    "converted to RGB (right)": "RGB로 변환함 (맞음)",
    "read as rgb8 (right)": "rgb8로 읽음 (맞음)",
    "read as bgr8 (red turns blue)": "bgr8로 읽음 (빨강이 파랑으로)",
    "cv_bridge way: imgmsg_to_cv2(msg, 'bgr8')": "cv_bridge 방식: imgmsg_to_cv2(msg, 'bgr8')",
    "kit way: cl.image_from_msg(msg)": "kit 방식: cl.image_from_msg(msg)",
    "hue 0-10": "색상 0-10",
    "hue 170-180": "색상 170-180",
    "OR of both": "두 마스크의 OR",
    "red preset": "red 프리셋",
    "orange preset": "orange 프리셋",
    "raw mask: specks everywhere": "원본 마스크: 곳곳에 잡음",
    "raw": "원본",
    "eroded": "침식",
    "dilated": "팽창",
    "open": "열림 (침식 후 팽창)",
    "close": "닫힘 (팽창 후 침식)",
    "lecture: erode 1, dilate 2": "강의: 침식 1회, 팽창 2회",
    "contour, bbox and centroid": "윤곽선, 외접 사각형, 중심점",
    "zoomed: red dot = centroid, green cross = bbox centre":
        "확대: 빨간 점 = 중심점, 초록 십자 = 사각형 중심",
    "OpenCV hue (0-179)": "OpenCV 색상 H (0-179)",
    "deadband": "허용 오차 구간",
    "robot path": "로봇 경로",
    "ball": "공",
    "end": "끝",
    "y (m, left is +)": "y (m, 왼쪽이 +)",
    "x (m, forward)": "x (m, 앞쪽)",
    "y (m)": "y (m)",
    "x (m)": "x (m)",
    "command": "명령",
    "angular.z commanded": "angular.z 명령",
    "linear.x commanded": "linear.x 명령",
    "actual": "실제",
    "area (px)": "면적 (px)",
    "time (s)": "시간 (s)",
    "error_x (px)": "error_x (px)",
    "distance (m)": "거리 (m)",
    "measured (sample images)": "측정값 (샘플 이미지)",
    "linear.x (m/s)": "linear.x (m/s)",
    "area": "면적",
    "stopped": "정지",
    "collided": "충돌",
    "final": "최종 거리",
    "frame": "프레임",
}


@lru_cache(maxsize=32)
def _lang_of_file(path: str) -> str | None:
    try:
        meta = json.loads(Path(path).read_text(encoding="utf-8")).get("metadata", {})
    except (OSError, ValueError):
        return None
    lang = meta.get("colorlab", {}).get("lang")
    return lang if lang in LANGUAGES else None


def notebook_lang(path: str | os.PathLike) -> str:
    """The language a notebook file declares ('en' when it declares none)."""
    return _lang_of_file(str(path)) or "en"


def current() -> str:
    """'ko' or 'en': COLORLAB_LANG, else the running notebook's own metadata, else English."""
    forced = os.environ.get("COLORLAB_LANG", "").strip().lower()[:2]
    if forced in LANGUAGES:
        return forced
    session = os.environ.get("JPY_SESSION_NAME")
    if session:
        return _lang_of_file(session) or "en"
    return "en"


def label(text: str, lang: str | None = None) -> str:
    """`text` in the current language, when the kit knows the words; else unchanged."""
    if (lang or current()) == "ko":
        return KO.get(text, text)
    return text


def say(en: str, ko: str, lang: str | None = None) -> str:
    """Pick the sentence for the current language (messages written in both at the call site)."""
    return ko if (lang or current()) == "ko" else en


__all__ = ["KO", "LANGUAGES", "current", "label", "notebook_lang", "say"]
