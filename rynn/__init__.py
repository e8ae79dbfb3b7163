"""rynn: a unified vision-language-action model and world model over one shared token vocabulary."""

__version__ = "0.1.0"
