#!/usr/bin/env python3
"""What each hub server runs as its own Unix user: pull the lessons, then start jupyterhub-singleuser.

The lessons come from the hub's git repository for the student's language, merged by
nbgitpuller: on first login a clone in ~/lessons; later, new and changed lessons arrive while
the student's own edits win (nbgitpuller's rules). A failed pull is reported and the server
starts anyway: a student always gets their work.
"""

import os
import sys

repo = os.environ.get("COLORLAB_LESSONS_REPO")
if repo:
    # the lesson repository belongs to root and git refuses other owners' repositories; the hub's
    # gitconfig names it safe (only for the pull: `-c` and GIT_CONFIG_COUNT do not reach a local
    # clone's upload-pack, a global config does)
    saved = os.environ.get("GIT_CONFIG_GLOBAL")
    os.environ["GIT_CONFIG_GLOBAL"] = os.environ.get("COLORLAB_HUB_GITCONFIG", "/dev/null")
    try:
        from nbgitpuller.pull import GitPuller

        target = os.path.join(os.path.expanduser("~"), "lessons")
        for _line in GitPuller(f"file://{repo}", target, branch="main", depth=1).pull():
            pass  # git's progress lines; nothing to show
        print(f"[colorlab] lessons up to date in {target}", file=sys.stderr)
    except Exception as exc:  # the server must start even if the pull fails
        print(
            f"[colorlab] could not update the lessons ({type(exc).__name__}: {exc}); "
            "starting with what is there",
            file=sys.stderr,
        )
    if saved is None:
        os.environ.pop("GIT_CONFIG_GLOBAL", None)
    else:
        os.environ["GIT_CONFIG_GLOBAL"] = saved

if sys.argv[1:] == ["--pull-only"]:
    sys.exit(0)
os.execv(sys.executable, [sys.executable, "-m", "jupyterhub.singleuser", *sys.argv[1:]])
