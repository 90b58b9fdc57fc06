# NDRT 2020, Notre Dame Rocketry Team, Three Oaks (MI), 2020-02-23 — validation against the log.
# Figures from PHYSICS.md section 7 unless noted; RocketPy's NDRT 2020 example
# (docs/examples/ndrt_2020_flight_sim.ipynb) for positions, the motor structure and inertia.
#   mass       23.321 kg loaded, 2.475 kg propellant -> dry_mass 20.846 kg (18.998 kg airframe
#              + 1.848 kg motor structure)
#   dry_cg     (18.998 * 1.300 + 1.848 * 3.041) / 20.846 = 1.454 m from the nose tip (airframe
#              centre of mass 1.3 m; motor structure at the grains' centre, 0.35 m forward of
#              the nozzle at 3.391 m)
#   inertia    73.316 kg m^2 (RocketPy's example, about the airframe's centre of mass)
#   aero       constant CD 0.44; CN_alpha and CP from Barrowman (geometry below)
#   geometry   tangent ogive nose 0.610 m; 3 fins (span 0.165, root 0.152, tip 0.0762 m,
#              leading edge at 3.050 m, 13 deg sweep -> 0.0381 m); the 203 -> 155 mm
#              transition at 1.2 m (0.127 m long) entered as the boattail (the aft body's smaller
#              diameter is not modelled)
#   motor      motors/Cesaroni_4895L1395-P.eng: the measured L1395 curve (RocketPy's
#              data/motors/cesaroni, see motors/README.md), 4895 N s over 3.45 s, 2.475 kg. The
#              earlier reconstruction, motors/L1395_reconstructed.eng, is kept for comparison only
#   weather    standard atmosphere at 206 m; wind about 1 m/s (RocketPy's example nominal)
# Assumptions (not published): fin thickness 5 mm, wind direction 0 deg, the uncertainties.
name: ndrt_2020
site:
  latitude: 41.775447 deg
  longitude: -86.572467 deg
  elevation: 206 m
launch:
  rail_length: 3.353 m
  elevation: 90 deg
  azimuth: 181 deg
wind:
  speed: 1 m/s
  direction: 0 deg
  reference_height: 10 m
  profile: power_law
  exponent: 0.143
atmosphere:
  model: standard
rocket:
  diameter: 203 mm
  length: 3.391 m
  dry_mass: 20.846 kg
  dry_cg: 1.454 m
  dry_pitch_inertia: 73.316 kg m^2
  aerodynamics:
    barrowman: true
    cd: 0.44
  geometry:
    nose: {shape: ogive, length: 0.610 m}
    fins: {count: 3, root_chord: 0.152 m, tip_chord: 0.0762 m, span: 0.165 m, sweep: 0.0381 m,
           position: 3.050 m, thickness: 5 mm}
    boattail: {length: 0.127 m, aft_diameter: 155 mm, position: 1.2 m}
motor:
  thrust_curve: motors/Cesaroni_4895L1395-P.eng
  position: 3.391 m
  propellant_mass: 2.475 kg
  propellant_cg: 3.041 m
recovery:
  - {name: drogue, cd_area: 0.43779 m^2, deploy: apogee, delay: 1 s}     # 1.5 * pi * 0.6096^2 / 4
  - {name: main, cd_area: 16.0526 m^2, deploy: altitude, altitude: 167.64 m}  # 2.2 * pi * 3.048^2 / 4
simulation:
  flights: 500
  seed: 2020
  dt: 0.01 s
  descent_dt: 0.05 s
  output_dt: 0.1 s
  keep_trajectories: 100
  max_time: 900 s
uncertainty:
  dispersions:
    rocket.dry_mass: {distribution: normal, sigma: 0.1 kg}
    motor.thrust_scale: {distribution: normal, mean: 1.0, sigma: 0.03}
    motor.burn_time_scale: {distribution: normal, mean: 1.0, sigma: 0.03}  # 0.1 s of 3.433 s
    rocket.aerodynamics.cd_scale: {distribution: normal, mean: 1.0, sigma: 0.05}
    launch.elevation: {distribution: truncated_normal, sigma: 1 deg, low: 85 deg, high: 90 deg}
    wind.speed: {distribution: uniform, low: 0 m/s, high: 2 m/s}
    wind.direction: {distribution: uniform, low: 0 deg, high: 360 deg}
