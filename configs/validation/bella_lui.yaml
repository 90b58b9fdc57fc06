# Bella Lui, EPFL Rocket Team, Kaltbrunn (CH), 2020-02-22 — validation against the flight log.
# Figures from PHYSICS.md section 7 unless noted; RocketPy's Bella Lui example
# (docs/examples/bella_lui_flight_sim.ipynb) for the positions along the body and the motor.
#   mass       18.227 kg with the motor casing but without the 1.373 kg propellant: the
#              source is RocketPy's example, whose rocket mass excludes propellant
#              ("rocket_mass": 18.227 "# propellant mass = 1.373"); lift-off 19.600 kg
#   positions  RocketPy's example, relative to the centre of mass: nose tip +1.3 m, nozzle
#              -1.1356 m, fins' leading edge -0.75 m, tail -1.0856 m, propellant -1 m. From the
#              nose tip: dry_cg 1.3 m, fins 2.05 m, boattail 2.3856 m, nozzle = length 2.4356 m
#   inertia    0.78267 kg m^2 (published; used as given)
#   aero       CD(Mach) from the published values; CN_alpha and CP from Barrowman (geometry)
#   motor      motors/AeroTech_K828FJ.eng: the measured K828FJ curve (RocketPy's data/motors/aerotech,
#              see motors/README.md), 2072 N s over 2.5 s; propellant 1.373 kg (published)
#              overrides the file's 1.45 kg. The earlier reconstruction, motors/K828FJ_reconstructed.eng
#              (2157 N s, 2.43 s), is kept for comparison only
#   weather    standard atmosphere at 407 m (no pad sounding used); wind about 1 m/s
# Assumptions (not published): fin sweep 0.155 m (unswept trailing edge), fin thickness 4 mm,
#   wind direction 0 deg (RocketPy's example nominal), the uncertainties below.
name: bella_lui
site:
  latitude: 47.213476 deg
  longitude: 9.003336 deg
  elevation: 407 m
launch:
  rail_length: 4.2 m
  elevation: 89 deg
  azimuth: 45 deg
wind:
  speed: 1 m/s
  direction: 0 deg
  reference_height: 10 m
  profile: power_law
  exponent: 0.143
atmosphere:
  model: standard
rocket:
  diameter: 156 mm
  length: 2.4356 m
  dry_mass: 18.227 kg
  dry_cg: 1.3 m
  dry_pitch_inertia: 0.78267 kg m^2
  aerodynamics:
    barrowman: true
    cd_power_off: {mach: [0.01, 0.02, 0.04, 0.28, 0.29, 0.45, 0.49],
                   value: [0.51, 0.46, 0.43, 0.43, 0.44, 0.44, 0.46]}
    cd_power_on: {mach: [0.01, 0.02, 0.04, 0.28, 0.29, 0.45, 0.49],
                  value: [0.51, 0.46, 0.43, 0.43, 0.44, 0.44, 0.46]}
  geometry:
    nose: {shape: ogive, length: 0.242 m}
    fins: {count: 3, root_chord: 0.280 m, tip_chord: 0.125 m, span: 0.200 m, sweep: 0.155 m,
           position: 2.05 m, thickness: 4 mm}
    boattail: {length: 0.050 m, aft_diameter: 135 mm, position: 2.3856 m}
motor:
  thrust_curve: motors/AeroTech_K828FJ.eng
  position: 2.4356 m
  propellant_mass: 1.373 kg
  propellant_cg: 2.3 m
recovery:
  - {name: drogue, cd_area: 0.785398 m^2, deploy: apogee, delay: 1 s}
simulation:
  flights: 500
  seed: 2020
  dt: 0.01 s
  descent_dt: 0.05 s
  output_dt: 0.1 s
  keep_trajectories: 100
  max_time: 600 s
uncertainty:
  dispersions:
    rocket.dry_mass: {distribution: normal, sigma: 0.1 kg}         # scale reading
    motor.thrust_scale: {distribution: normal, mean: 1.0, sigma: 0.03}   # impulse +-3 % (1 sigma)
    motor.burn_time_scale: {distribution: normal, mean: 1.0, sigma: 0.04} # 0.1 s of 2.43 s
    rocket.aerodynamics.cd_scale: {distribution: normal, mean: 1.0, sigma: 0.05}
    launch.elevation: {distribution: truncated_normal, sigma: 0.5 deg, low: 87 deg, high: 90 deg}  # a rail cannot pass the vertical
    wind.speed: {distribution: uniform, low: 0 m/s, high: 2 m/s}
    wind.direction: {distribution: uniform, low: 0 deg, high: 360 deg}
