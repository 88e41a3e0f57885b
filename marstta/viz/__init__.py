"""Figures, video and previews. Imported only by the CLI, the scripts and the demo: nothing
in the pipeline depends on plotting."""
