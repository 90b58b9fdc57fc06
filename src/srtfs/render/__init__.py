"""Presentation only: KML (``srtfs.render.kml``), PNG plots (``srtfs.render.plots``) and rich
tables (``srtfs.render.tables``). Nothing here computes beyond layout; import a module when you
need it (this package imports nothing heavy)."""


def whole(value: float) -> str:
    """A distance in whole units for a sentence: '1,234', '0' for what rounds to zero from below
    (not '-0')."""
    text = f"{value:,.0f}"
    return "0" if text == "-0" else text
