"""The insect-hover command: main.py and one module per subcommand."""
