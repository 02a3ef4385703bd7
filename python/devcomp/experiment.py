"""`python -m devcomp.experiment`: evolve one treatment and write its run directory.

The command is `devcomp.cli.experiment` (also `devcomp experiment`); this module only runs it.
"""

if __name__ == "__main__":
    import sys

    from .cli.experiment import entry

    sys.exit(entry())
