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


def offset_text(east_m: float, north_m: float, of: str = "the pad") -> str:
    """'979 m west, 12 m north of the pad': the side named, never a negative distance."""
    def side(value: float, ahead: str, behind: str) -> str:
        text = whole(abs(value))
        return f"{text} m {behind if value < 0 and text != '0' else ahead}"

    return f"{side(east_m, 'east', 'west')}, {side(north_m, 'north', 'south')} of {of}"
