"""The world without a robot: where frames come from when no camera is there.

    scene   a pinhole Pi Camera v2 renderer with exact ground truth (mask, centroid, area)
    sim     a closed-loop TurtleBot3 Burger around the unchanged Follower
    data    sample_images/ with their annotations, and frames from ROS 2 bags

It calls the pipeline (colorlab's top level), never the other way round.
"""

__all__: list[str] = []   # import the modules themselves: colorlab.world.scene, .sim, .data
