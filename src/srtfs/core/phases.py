"""The phase table: each phase names its right-hand side and the events it watches.

=========  ==================  ===========================================================
phase      right-hand side     events (→ next phase)
=========  ==================  ===========================================================
RAIL       dynamics.body       rail exit (→ ASCENT); stuck on the rail (failure)
ASCENT     dynamics.body       burnout, apogee, a deployment (→ CANOPY), landing (→ DONE)
CANOPY     dynamics.canopy     apogee, further deployments, landing (→ DONE)
=========  ==================  ===========================================================

Every phase also watches max_time and numerical blow-ups (failures). A flight carries its phase
as an integer; adding a phase is a row here, its right-hand side in ``dynamics`` and its events
in ``kernel``. Status codes are listed once, in ``records.STATUS_CODES``.
"""

from __future__ import annotations

import numpy as np

from srtfs.core.records import STATUS_CODES

RAIL, ASCENT, CANOPY, DONE = 0, 1, 2, 3
PHASE_NAMES = ("rail", "ascent", "canopy", "done")

# events, as bit flags a phase watches
EV_RAIL_EXIT, EV_STUCK, EV_BURNOUT, EV_APOGEE, EV_DEPLOY, EV_LANDING = (1 << k for k in range(6))
WATCHES = np.array([
    EV_RAIL_EXIT | EV_STUCK | EV_BURNOUT,                       # RAIL
    EV_BURNOUT | EV_APOGEE | EV_DEPLOY | EV_LANDING,           # ASCENT
    EV_APOGEE | EV_DEPLOY | EV_LANDING,                        # CANOPY
    0,                                                          # DONE
], dtype=np.int64)
BODY_PHASES = (RAIL, ASCENT)  # phases flown with dynamics.body (the others: dynamics.canopy)


def _code(text: str) -> int:
    return next(k for k, v in STATUS_CODES.items() if v == text)


ST_NOT_FLOWN = _code("not flown yet")
ST_OK = _code("ok")
ST_NAN = _code("non-finite state (NaN or infinity)")
ST_RAIL = _code("never left the rail")
ST_NO_APOGEE = _code("never reached apogee")
ST_TIMEOUT = _code("exceeded max_time before landing")

# recovery triggers
TRIGGERS = ("apogee", "altitude", "time")
TRIGGER_CODES = {name: k for k, name in enumerate(TRIGGERS)}
TRIG_APOGEE, TRIG_ALTITUDE, TRIG_TIME = range(3)
# columns of a flight's device table (D, 5)
DEVICE_FIELDS = ("cd_area", "delay", "altitude", "time", "inflation_time", "failed")
DEV_AREA, DEV_DELAY, DEV_ALTITUDE, DEV_TIME, DEV_INFLATION, DEV_FAILED = range(6)

# separation triggers (a segment's end) and their codes
SEPARATION_TRIGGERS = ("burnout", "time", "altitude")
SEP_NONE, SEP_BURNOUT, SEP_TIME, SEP_ALTITUDE = -1, 0, 1, 2
ST_INHIBIT_TILT = _code("upper stage not ignited: tilt beyond ignition.max_tilt")
ST_INHIBIT_SPEED = _code("upper stage not ignited: speed below ignition.min_speed")
ST_INHIBIT_ALTITUDE = _code("upper stage not ignited: altitude below ignition.min_altitude")
ST_IGNITION_FAILED = _code("upper stage ignition failed")
ST_NO_SEPARATION = _code("stages never separated (the stack landed before its separation)")

DIVERGED = 1e7  # |position| (m), |velocity| (m/s) or |rate| beyond this is a numerical blow-up
TIME_TOL_S = 1e-9
