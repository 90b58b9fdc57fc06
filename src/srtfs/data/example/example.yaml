# srtfs example: a 6 in, 10,000 ft-class high-power rocket on a Cesaroni N2500-class motor,
# flown from Spaceport America (New Mexico). Figures:
#   motor      motors/N2500_example.eng, built from the published N2500 figures (see its header)
#   airframe   6 in (152.4 mm) diameter, 3.2 m long, 42 kg without propellant (airframe,
#              avionics, recovery, a payload, and the motor case: 11.668 kg loaded − 6.778 kg
#              propellant = 4.89 kg), an ogive nose and four trapezoidal fins: a 10,000 ft-class
#              university rocket (about 10,400 ft AGL nominal).
#   aero       Barrowman normal force and centre of pressure from the geometry below; CD from the
#              table in aero/example_cd.csv (srtfs's own drag build-up of this geometry, at the
#              default 20 um roughness: the table replaces the build-up, so no roughness here).
name: example
site:
  latitude: 32.99 deg
  longitude: -106.97 deg
  elevation: 1400 m
  temperature: 30 degC
  pressure: 86000 Pa
  relative_humidity: 0.3
launch:
  rail_length: 5.2 m
  elevation: 85 deg
  azimuth: 90 deg
wind:
  speed: 5 m/s
  direction: 270 deg
  reference_height: 10 m
  profile: power_law
  exponent: 0.143
  turbulence_intensity: 0.1
atmosphere:
  model: standard
rocket:
  diameter: 6 in
  length: 3.2 m
  dry_mass: 42 kg
  dry_cg: 1.95 m
  dry_pitch_inertia: 34 kg m^2
  aerodynamics:
    barrowman: true
    cd_power_off: aero/example_cd.csv
  geometry:
    nose: {shape: ogive, length: 0.6 m}
    fins: {count: 4, root_chord: 0.3 m, tip_chord: 0.12 m, span: 0.15 m, sweep: 0.18 m,
           position: 2.85 m, thickness: 4 mm}
    boattail: {length: 0.1 m, aft_diameter: 5 in, position: 3.1 m}
motor:
  thrust_curve: motors/N2500_example.eng
  position: 3.2 m
recovery:
  - {name: drogue, cd_area: 0.6 m^2, deploy: apogee, delay: 1 s}
  - {name: main, cd_area: 9 m^2, deploy: altitude, altitude: 1000 ft}
simulation:
  flights: 500
  seed: 2017
  dt: 0.01 s
  descent_dt: 0.05 s
  output_dt: 0.1 s
  keep_trajectories: 200
  max_time: 1800 s
uncertainty:
  dispersions:
    rocket.dry_mass: {distribution: normal, sigma: 0.25 kg}
    launch.elevation: {distribution: normal, sigma: 0.5 deg}
    wind.speed: {distribution: uniform, low: 2 m/s, high: 8 m/s}
    wind.direction: {distribution: normal, sigma: 15 deg}
    motor.thrust_scale: {distribution: normal, mean: 1.0, sigma: 0.03}
    rocket.aerodynamics.cd_scale: {distribution: normal, mean: 1.0, sigma: 0.05}
    recovery.main.cd_area: {distribution: uniform, half_width: 10 %}
  noise:
    motor.thrust_scale: {process: gaussian, sigma: 0.01}
    rocket.aerodynamics.cd_scale: {process: uniform, half_width: 0.02}
    atmosphere.density_scale: {process: wiener, sigma: 0.002}
