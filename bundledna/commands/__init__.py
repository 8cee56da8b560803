"""One module per subcommand; see ``bundledna.cli.COMMANDS``."""
