# Generated from colorlab.FollowerConfig (tests check it). Hue is OpenCV 0-179.
color_follower_node:
  ros__parameters:
    # camera topic to follow (read at start); allowed: a non-empty text
    image_topic: "/camera/image_raw"
    # velocity command topic (read at start); allowed: a non-empty text
    cmd_vel_topic: "/cmd_vel"
    # color preset to follow, or 'custom' for custom_hsv_*; allowed: one of red, green, blue, yellow, orange, purple, custom
    target_color: "red"
    # forward speed, m/s; allowed: 0.0-0.22
    linear_speed: 0.08
    # turn rate per pixel of error_x, rad/s/px; allowed: 0.0-0.05
    angular_gain: 0.004
    # smallest blob accepted as the target, px; allowed: 0-2000000
    min_area: 800
    # stop when the target's area reaches this, px; allowed: 1-2000000
    stop_area: 18000
    # largest turn rate, rad/s; allowed: 0.0-2.84
    max_angular_speed: 0.8
    # no turning while |error_x| is at most this, px; allowed: 0-2000
    image_center_tolerance: 40
    # lower (h, s, v) for target_color custom; hue 0-179; allowed: three whole numbers (h 0-179, s 0-255, v 0-255)
    custom_hsv_lower: [0, 100, 80]
    # upper (h, s, v) for target_color custom; a lower h above it wraps; allowed: three whole numbers (h 0-179, s 0-255, v 0-255)
    custom_hsv_upper: [10, 255, 255]
    # flip before processing; 'both' is the lecture's 180-degree turn; allowed: one of none, horizontal, vertical, both
    image_flip: "both"
    # 1: angular.z = -gain*error_x as in the lecture; -1 reverses it; allowed: one of 1, -1
    turn_sign: 1
    # stop if no frame arrives for this long, s; allowed: 0.05-10.0
    frame_timeout: 0.5
    # debug/mask images: auto = only while someone subscribes; allowed: one of auto, always, never
    publish_debug: "auto"
    # size of the debug/mask images relative to the frame; allowed: 0.1-1.0
    debug_scale: 1.0
    # after arriving, drive again only below stop_area*(1-this); allowed: 0.0-0.5
    stop_hysteresis: 0.0
    # process frames at this fraction of full resolution; allowed: 0.1-1.0
    process_scale: 1.0
    # side of the square erode/dilate kernel, px; allowed: 1-31
    kernel_size: 5
    # erode passes; allowed: 0-10
    erode_iterations: 1
    # dilate passes; allowed: 0-10
    dilate_iterations: 2
