"""Scenes whose renders by the original renderer (colorlab 0.1, before issue 15) are kept in
tests/data/render_reference/, so a faster renderer can be held to the same look and truth."""

from __future__ import annotations

from colorlab.world.scene import Camera, Lighting, Obj, Scene, ball_scene, place


def cases() -> dict[str, tuple[Scene, Camera]]:
    small = Camera(320, 240)
    clutter = (Obj("cube", "blue", *place(1.5, -12), 0.06, role="clutter", yaw_deg=30),
               Obj("cylinder", "green", *place(0.9, -20), 0.04, role="clutter"),
               Obj("cone", "yellow", *place(1.3, 22), 0.06, role="clutter"))
    return {
        "ball_wood": (ball_scene("red", 1.0, 10.0, seed=1, noise=0), Camera()),
        "clutter_640": (ball_scene("red", 1.0, 10.0, seed=2, noise=0).with_objects(*clutter), Camera()),
        "clutter_320": (ball_scene("red", 1.0, 10.0, seed=3, noise=0).with_objects(*clutter), small),
        "shapes_tiles": (Scene((Obj("cube", "purple", *place(1.1, -8), 0.06, yaw_deg=25),
                                Obj("cone", "orange", *place(0.9, 12), 0.06, role="distractor")),
                               floor="tiles", seed=4, noise=0), Camera()),
        "posed_carpet": (Scene((Obj("cylinder", "yellow", 1.2, 0.8, 0.05, height=0.15),),
                               cam_x=0.4, cam_y=-0.3, cam_yaw_deg=35, floor="carpet", seed=5, noise=0,
                               lighting=Lighting(white_balance=0.6, sun_azimuth_deg=-60)), Camera()),
        "corner_concrete": (Scene((Obj("ball", "green", 2.2, 2.0, 0.08),), cam_x=0.5, cam_y=0.5,
                                  cam_yaw_deg=45, floor="concrete", seed=6, noise=0), small),
        "dim_blur_upside": (ball_scene("blue", 0.6, -15, lighting=Lighting(ambient=0.3, sun=0.35,
                                                                           exposure=0.7),
                                       blur=1.0, noise=4, seed=7), Camera(320, 240, upside_down=True)),
        "near_edge": (ball_scene("red", 0.35, 25.0, radius=0.05, seed=8, noise=0), small),
        "wall_close": (Scene((Obj("cube", "red", 2.8, 0.0, 0.1),), cam_x=1.8, floor="wood", seed=9, noise=0,
                             lighting=Lighting(shadows=True, sun_elevation_deg=30)), Camera()),
    }
