"""Plain-word hints for the errors students meet most in the exercises, in English and Korean.

`hint(ename, evalue, lang)` looks at an error's type and message (as a test cell's output holds
them) and returns one sentence saying what probably went wrong and what to do, or None.
"""

from __future__ import annotations

import re
from dataclasses import dataclass


@dataclass(frozen=True)
class Hint:
    pattern: str          # a regex searched in "ename: evalue"
    en: str
    ko: str


HINTS: tuple[Hint, ...] = (
    Hint(r"NotImplementedError",
         "This function is still the stub: write it where it says YOUR CODE HERE, run its cell, save, "
         "and check again.",
         "아직 함수를 작성하지 않았습니다(NotImplementedError): YOUR CODE HERE 자리에 코드를 작성하고 "
         "그 셀을 실행한 뒤 저장하고 다시 확인하십시오."),
    Hint(r"lb\.type\(\) == ub\.type\(\)|inRange.*(type|size)|Sizes of input arguments do not match",
         "cv2.inRange needs lower and upper bounds of the same kind: make both np.array([...], np.uint8) "
         "(or both plain tuples of ints), with three values each.",
         "cv2.inRange의 하한과 상한은 같은 종류여야 합니다: 둘 다 np.array([...], np.uint8)로 만들거나 "
         "둘 다 정수 세 개짜리 튜플로 주십시오."),
    Hint(r"expected dtype uint8, got bool",
         "Your mask is True/False. A mask is uint8 with 0 and 255: use `mask.astype(np.uint8) * 255`.",
         "마스크가 True/False(bool)입니다. 마스크는 0과 255로 된 uint8이어야 합니다: "
         "`mask.astype(np.uint8) * 255`를 사용하십시오."),
    Hint(r"expected dtype uint8, got (float|int)",
         "Your mask has the wrong dtype. OpenCV masks are uint8: convert with `.astype(np.uint8)` "
         "(after making sure the values are 0 and 255).",
         "마스크의 dtype이 맞지 않습니다. OpenCV 마스크는 uint8입니다: 값이 0과 255인지 확인한 뒤 "
         "`.astype(np.uint8)`로 변환하십시오."),
    Hint(r"only 0 and 255, found \[0, 1\]|found \[1\]",
         "Your mask holds 1 where it should hold 255: multiply by 255.",
         "마스크에 255 대신 1이 들어 있습니다: 255를 곱하십시오."),
    Hint(r"expected a numpy array, got (list|tuple)",
         "You returned a Python list; return a NumPy array (np.array(...) or what cv2 gives back).",
         "Python 리스트를 반환했습니다. NumPy 배열(np.array(...) 또는 cv2 함수의 결과)을 반환하십시오."),
    Hint(r"expected a numpy array, got NoneType|got None\b|'NoneType' object",
         "Your function returned None: is a `return` missing, or does one branch fall through?",
         "함수가 None을 반환했습니다: return이 빠졌거나, "
         "어떤 경우에 return 없이 끝나지 않는지 확인하십시오."),
    Hint(r"expected shape",
         "The mask's shape differs: a mask has the image's height and width and no channel axis (2-D).",
         "마스크의 모양(shape)이 다릅니다: 마스크는 이미지와 "
         "높이·너비가 같고 채널 축이 없는 2차원 배열입니다."),
    Hint(r"expected a number, got (tuple|list|ndarray)",
         "Return one number, not a tuple, list or array: e.g. `float(value)`.",
         "튜플, 리스트, 배열이 아니라 숫자 하나를 반환하십시오: 예를 들어 `float(value)`."),
    Hint(r"expected a finite number, got nan|NaN",
         "A NaN input must give 0.0 (a robot that cannot measure stops): test it with math.isfinite().",
         "NaN이 들어오면 0.0을 반환해야 합니다(측정할 수 없으면 로봇은 정지합니다): math.isfinite()로 "
         "확인하십시오."),
    Hint(r"NameError: name '(\w+)' is not defined",
         "A name is not defined: run the cells above (Run > Run All Above), and check the spelling.",
         "정의되지 않은 이름이 있습니다: 위의 셀을 먼저 실행하고(Run > Run All Above) 철자를 확인하십시오."),
    Hint(r"Unsupported data type|src data type|depth.*not supported|!_src\.empty\(\)",
         "OpenCV refused the array: masks and images must be uint8 NumPy arrays, not bool, float or empty.",
         "OpenCV가 배열을 받지 않았습니다: 마스크와 이미지는 bool, "
         "float, 빈 배열이 아닌 uint8 NumPy 배열이어야 "
         "합니다."),
    Hint(r"differ from the expected mask",
         "Some pixels differ: check that both ends of the range are inclusive (<=) and, for red, the wrap "
         "through hue 0 (low hue above high hue).",
         "일부 픽셀이 다릅니다: 범위의 양 끝을 포함(<=)했는지, 빨간색처럼 하한 색상이 상한보다 크면 "
         "0을 지나 한 바퀴 도는지 확인하십시오."),
)


def hint(ename: str, evalue: str, lang: str = "en") -> str | None:
    """The first matching hint for this error in `lang` ('en' or 'ko'), or None."""
    text = f"{ename}: {evalue}"
    for h in HINTS:
        if re.search(h.pattern, text):
            return h.ko if lang == "ko" else h.en
    return None


__all__ = ["HINTS", "Hint", "hint"]
