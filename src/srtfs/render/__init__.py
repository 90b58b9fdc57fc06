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


def landings_text(count: int, adjective: str = "") -> str:
    """'1 landing', '2 landings' ('2 successful landings' with an ``adjective``)."""
    kind = f"{adjective} " if adjective else ""
    return f"{count} {kind}landing" if count == 1 else f"{count} {kind}landings"


FEW_MARK = "—*"  # a table's cell of a CEP (an ellipse) of too few landings: no zone, see the note
FEW_LISTED = 8  # entries a few-landings note names before "and N more"


def few_landings_note(subject: str, why: str, few: list[tuple[str, int]]) -> str | None:
    """The line under a table whose ``FEW_MARK`` cells are of too few landings: '* CEP of fewer
    than 3 successful landings is no landing zone (why; --json keeps the numbers): wind.speed=1
    (1 landing), ...'; None when ``few`` (label, landings) is empty."""
    from srtfs.analysis.cep import MIN_ZONE_LANDINGS

    if not few:
        return None
    named = [f"{label} ({landings_text(n)})" for label, n in few[:FEW_LISTED]]
    if len(few) > FEW_LISTED:
        named.append(f"and {len(few) - FEW_LISTED} more")
    return (f"{FEW_MARK[-1]} {subject.format(n=MIN_ZONE_LANDINGS)} ({why}; --json keeps the numbers): "
            f"{', '.join(named)}")


def few_landings(count) -> bool:
    """Whether ``count`` successful landings (None: not known) are too few for a landing zone
    (``analysis.cep.MIN_ZONE_LANDINGS``), though at least one."""
    from srtfs.analysis.cep import MIN_ZONE_LANDINGS

    return count is not None and 0 < count < MIN_ZONE_LANDINGS


def zone_note(zone: dict) -> str | None:
    """What a map of the landing zone (``analysis.cep.landing_zone``) leaves out and why, in a
    sentence or two; None when it draws every CEP ring and ellipse."""
    from srtfs.analysis.cep import MIN_ZONE_LANDINGS, drawn_ellipses, drawn_rings

    n, radii = zone["flights"], zone["cep_m"]
    need = (f"CEP rings and dispersion ellipses need at least {MIN_ZONE_LANDINGS} landings: "
            "none drawn")
    if n == 1:
        return f"{need} (the CEP radii of one landing are 0 m, its ellipses undefined)."
    if n < MIN_ZONE_LANDINGS:
        half = whole(max(radii.values(), default=0.0), 1)
        return (f"{need} (with {n}, every CEP radius is half their separation, {half} m, and "
                "the ellipses have no width).")
    rings = drawn_rings(zone)
    notes = []
    if not rings and radii:
        notes.append("Every landing at one point: the CEP radii and ellipses are 0 m and are "
                     "not drawn.")
    else:
        drawn = {level for level, _ in rings}
        zero = [f"CEP{level}" for level in radii if level not in drawn]
        if zero:
            notes.append(f"{', '.join(zero)} {'is' if len(zero) == 1 else 'are'} 0 m: not drawn.")
        if zone.get("ellipses") and not drawn_ellipses(zone):
            notes.append("The landings lie on one line: the ellipses have no width and are not "
                         "drawn.")
    return " ".join(notes) or None
