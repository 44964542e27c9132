"""Plain-word hints for the errors students meet most in the exercises (Korean in the catalogue).

`hint(ename, evalue, lang)` looks at an error's type and message (as a test cell's output holds
them) and returns one sentence saying what probably went wrong and what to do, or None.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from .lang import tr


@dataclass(frozen=True)
class Hint:
    pattern: str          # a regex searched in "ename: evalue"
    en: str               # the hint's English; its other languages are in the catalogue (lang.tr)


HINTS: tuple[Hint, ...] = (
    Hint(r"NotImplementedError",
         "This function is still the stub: write it where it says YOUR CODE HERE, run its cell, "
         "save, and check again."),
    Hint(r"lb\.type\(\) == ub\.type\(\)|inRange.*(type|size)|Sizes of input arguments do not match",
         "cv2.inRange needs lower and upper bounds of the same kind: make both np.array([...], "
         "np.uint8) (or both plain tuples of ints), with three values each."),
    Hint(r"expected dtype uint8, got bool",
         "Your mask is True/False. A mask is uint8 with 0 and 255: use `mask.astype(np.uint8) * "
         "255`."),
    Hint(r"expected dtype uint8, got (float|int)",
         "Your mask has the wrong dtype. OpenCV masks are uint8: convert with `.astype(np.uint8)` "
         "(after making sure the values are 0 and 255)."),
    Hint(r"only 0 and 255, found \[0, 1\]|found \[1\]",
         "Your mask holds 1 where it should hold 255: multiply by 255."),
    Hint(r"expected a numpy array, got (list|tuple)",
         "You returned a Python list; return a NumPy array (np.array(...) or what cv2 gives back)."),
    Hint(r"expected a numpy array, got NoneType|got None\b|'NoneType' object",
         "Your function returned None: is a `return` missing, or does one branch fall through?"),
    Hint(r"expected shape",
         "The mask's shape differs: a mask has the image's height and width and no channel axis "
         "(2-D)."),
    Hint(r"expected a number, got (tuple|list|ndarray)",
         "Return one number, not a tuple, list or array: e.g. `float(value)`."),
    Hint(r"expected a finite number, got nan|NaN",
         "A NaN input must give 0.0 (a robot that cannot measure stops): test it with "
         "math.isfinite()."),
    Hint(r"NameError: name '(\w+)' is not defined",
         "A name is not defined: run the cells above (Run > Run All Above), and check the spelling."),
    Hint(r"Unsupported data type|src data type|depth.*not supported|!_src\.empty\(\)",
         "OpenCV refused the array: masks and images must be uint8 NumPy arrays, not bool, float or "
         "empty."),
    Hint(r"differ from the expected mask",
         "Some pixels differ: check that both ends of the range are inclusive (<=) and, for red, the"
         " wrap through hue 0 (low hue above high hue)."),
)


def hint(ename: str, evalue: str, lang: str = "en") -> str | None:
    """The first matching hint for this error in `lang` ('en' or 'ko'), or None."""
    text = f"{ename}: {evalue}"
    for h in HINTS:
        if re.search(h.pattern, text):
            return tr(h.en, lang)
    return None


__all__ = ["HINTS", "Hint", "hint"]
