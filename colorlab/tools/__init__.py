"""For the instructor and the robot's operator: the `colorlab` command and what it runs.

    cli        `colorlab detect | evaluate | sim | preflight | replay | grade | bench`
    bench      the pipeline, renderer and simulator benchmarks
    preflight  checks of a robot's ROS set-up before a class
    replay     the follower over a recorded bag
    evaluate   detection metrics against annotated samples
    lecture    the lecture's own image_callback, transcribed: the baseline for parity and speed

May import everything in colorlab. The grader is not here: it is colorlab_grading, in grading/.
"""

__all__: list[str] = []   # import the modules themselves: colorlab.tools.cli, ...
