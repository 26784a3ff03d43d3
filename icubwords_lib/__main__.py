"""Entry point for ``python -m icubwords_lib``."""

import sys

if __name__ == "__main__":
    try:  # Ctrl-C while the library is still being imported: one line, as during a command
        from .cli import main

        status = main()
    except KeyboardInterrupt:
        print("python -m icubwords_lib: interrupted", file=sys.stderr)
        status = 130
    sys.exit(status)
