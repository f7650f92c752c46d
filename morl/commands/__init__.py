"""The ``morl`` command's subcommands, a module each, on the top floor: each module's
``register(subparsers)`` adds its subparsers and sets ``func`` (a callable taking the parsed
arguments and returning an exit status), which calls plain library functions and turns their
errors into one line on stderr. No library module imports this package.
"""
