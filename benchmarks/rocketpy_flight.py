"""One RocketPy flight of Calisto as a whole process (what ``bench_rocketpy.py`` times against a
whole ``srtfs run`` process of the same flight): import RocketPy, build the rocket of
``bench_rocketpy_calisto.py`` (calm, standard atmosphere, as ``configs/calisto.yaml``), fly
one ``Flight``, print its apogee.

    .venv/bin/python benchmarks/rocketpy_flight.py [WIND_EAST_MPS]
"""

import sys
import warnings

from bench_rocketpy_calisto import RAIL, rocketpy_calisto

warnings.filterwarnings("ignore")
from rocketpy import Flight  # noqa: E402  (after the warning filter, as a user's script would)

wind = float(sys.argv[1]) if len(sys.argv) > 1 else None
parts = rocketpy_calisto(wind_east_mps=wind) if wind else rocketpy_calisto()
flight = Flight(rocket=parts["rocket"], environment=parts["env"], **RAIL)
print(f"apogee {flight.apogee - parts['env'].elevation:.1f} m AGL at {flight.apogee_time:.2f} s")
