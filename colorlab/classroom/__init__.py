"""For the lessons and the students' exercises, not for the robot.

    widgets   the HSV tuner, the calibrator and the simulation player (ipywidgets)
    plots     matplotlib helpers the lessons draw with
    answers   the answer checks behind an exercise's "check my work" cell

May import the pipeline and colorlab.world.
"""

__all__: list[str] = []   # import the modules themselves: colorlab.classroom.widgets, ...
