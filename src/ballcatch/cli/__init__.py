"""Command-line interface: one module per command group; nothing imports this package."""
