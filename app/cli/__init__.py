"""The command line: ``rigscope`` (window or batch), ``rigscope lint``, ``--report``."""
