"""Entry point for ``python -m icubwords_lib``."""

import os
import sys

if __name__ == "__main__":
    try:  # Ctrl-C while the library is still being imported: one line, as during a command
        from icubwords_lib.cli.commands import main

        status = main()
    except KeyboardInterrupt:
        print("python -m icubwords_lib: interrupted", file=sys.stderr)
        status = 130
    if status in (130, 143):
        # Interrupted: every file is already complete or removed and every worker and kernel has
        # been ended by the command itself; leave now, without waiting at interpreter shutdown for
        # threads a library left blocked (the grader's notebook client, for one).
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(status)
    sys.exit(status)
