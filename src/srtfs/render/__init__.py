"""Presentation only: KML (``srtfs.render.kml``), PNG plots (``srtfs.render.plots``) and rich
tables (``srtfs.render.tables``). Nothing here computes beyond layout; import a module when you
need it (this package imports nothing heavy)."""


def unsigned_zero(text: str) -> str:
    """A formatted number that rounds to zero from below without its sign: '-0' → '0',
    '-0.0' → '0.0' (thousands separators allowed)."""
    return text[1:] if text.startswith("-") and float(text.replace(",", "")) == 0 else text


def whole(value: float, digits: int = 0) -> str:
    """A distance for a sentence or a table: '1,234' (``digits`` decimals), '0' for what rounds
    to zero from below (not '-0')."""
    return unsigned_zero(f"{value:,.{digits}f}")
