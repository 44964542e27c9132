"""The color_follower ROS 2 package: the lecture's node, over the colorlab library."""
