"""Seeing a plan: Meshcat playback and HTML export (``playback``), matplotlib figures (``figures``)."""
