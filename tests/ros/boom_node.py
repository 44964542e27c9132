"""The follower with a bug planted in Follower.step: frames 77 pixels wide raise RuntimeError.

Started by test_node_hardening as its own process (`python -m boom_node`), to show that an
unexpected exception inside a callback (not a bad frame: a bug) ends in a zero Twist, a counted
log line and a live node. Importing this module changes nothing.
"""


def main() -> None:
    from color_follower import color_follower_node

    from colorlab.follower import Follower

    step = Follower.step

    def buggy(self, frame):
        if frame.shape[1] == 77:
            raise RuntimeError("planted bug for a 77-pixel-wide frame")
        return step(self, frame)

    Follower.step = buggy
    color_follower_node.main()


if __name__ == "__main__":
    main()
