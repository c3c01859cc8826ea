"""The ``kilobee`` console command of the wheel: the Rust command line itself."""

import sys

# Importing the package registers this interpreter as the program host of C programs.
from . import _kilobee


def main(argv=None):
    """Runs the ``kilobee`` command line, as the Rust binary does, and exits with its status.

    Parameters
    ----------
    argv : list of str, optional
        The program name, then the arguments (default: ``sys.argv``).

    Returns
    -------
    NoReturn
        Never returns: exits the interpreter with the command's status (0
        done, 1 failed, 2 bad input, 3 a robot program crashed, hung or
        exited, 130 or 143 when interrupted).

    Raises
    ------
    SystemExit
        Always, with the command's status.
    """
    args = list(sys.argv if argv is None else argv)
    # clap names the program after argv[0]; the console script is `kilobee` either way.
    sys.stdout.flush()
    sys.exit(_kilobee._cli_main(args))
