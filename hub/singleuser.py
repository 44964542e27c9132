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
    # the lesson repository belongs to root; git refuses other owners' repositories by default
    os.environ.update(GIT_CONFIG_COUNT="1", GIT_CONFIG_KEY_0="safe.directory", GIT_CONFIG_VALUE_0="*")
    try:
        from nbgitpuller.pull import GitPuller

        target = os.path.join(os.path.expanduser("~"), "lessons")
        for line in GitPuller(repo, target, branch="main", depth=1).pull():
            pass
        print(f"[colorlab] lessons up to date in {target}", file=sys.stderr)
    except Exception as exc:  # the server must start even if the pull fails
        print(f"[colorlab] could not update the lessons ({type(exc).__name__}: {exc}); "
              "starting with what is there", file=sys.stderr)

os.execv(sys.executable, [sys.executable, "-m", "jupyterhub.singleuser", *sys.argv[1:]])
