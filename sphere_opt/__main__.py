"""``python -m sphere_opt``."""

import os
import sys

from .core import interrupts

interrupts.install()  # for the whole process, before the heavy imports: a signal after main() must not kill it half-way

try:
    from .cli import main

    code = main()
except KeyboardInterrupt:  # between the handler's installation and main()'s own guard
    print(f"error: interrupted ({interrupts.signal_name() or 'SIGINT'})", file=sys.stderr)
    code = interrupts.EXIT_INTERRUPTED
interrupts.only_note_signals()  # the run is over and its folder complete
if code == interrupts.EXIT_INTERRUPTED:  # exit now: tearing down a large NLP in CasADi takes seconds
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)
sys.exit(code)
