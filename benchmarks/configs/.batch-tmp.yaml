atmosphere:
  model: standard
launch:
  azimuth: 0 deg
  elevation: 85 deg
  rail_length: 3.8632 m
motor:
  position: 2.533 m
  propellant_cg: 2.136 m
  propellant_mass: 2.9559 kg
  thrust_curve: ../../../shared/data/motors/Cesaroni_M1670.eng
name: calisto
recovery:
- cd_area: 1.0 m^2
  delay: 1.5 s
  deploy: apogee
  name: drogue
- altitude: 800 m
  cd_area: 10.0 m^2
  delay: 1.5 s
  deploy: altitude
  name: main
rocket:
  aerodynamics:
    barrowman: true
    cd_power_off: ../../../shared/data/aero/calisto_cd_power_off.csv
    cd_power_on: ../../../shared/data/aero/calisto_cd_power_on.csv
  diameter: 0.127 m
  dry_cg: 1.38283 m
  dry_mass: 16.241 kg
  dry_pitch_inertia: 7.8645 kg m^2
  geometry:
    boattail:
      aft_diameter: 0.087 m
      length: 0.060 m
      position: 2.472656 m
    fins:
      count: 4
      position: 2.32756 m
      root_chord: 0.120 m
      span: 0.110 m
      sweep: 0.060 m
      thickness: 3 mm
      tip_chord: 0.060 m
    nose:
      length: 0.55829 m
      shape: von_karman
  length: 2.532656 m
simulation:
  descent_dt: 0.05 s
  dt: 0.01 s
  flights: 1
  keep_trajectories: 1
  max_time: 1800 s
  output_dt: 0.1 s
  seed: 2017
site:
  elevation: 1400 m
  latitude: 32.990254 deg
  longitude: -106.974998 deg
uncertainty:
  dispersions:
    launch.elevation:
      distribution: normal
      sigma: 0.5 deg
    motor.thrust_scale:
      distribution: normal
      mean: 1.0
      sigma: 0.03
    recovery.main.cd_area:
      distribution: uniform
      half_width: 10 %
    rocket.aerodynamics.cd_scale:
      distribution: normal
      mean: 1.0
      sigma: 0.05
    rocket.dry_mass:
      distribution: normal
      sigma: 0.25 kg
    wind.direction:
      distribution: normal
      sigma: 15 deg
    wind.speed:
      distribution: uniform
      high: 8 m/s
      low: 2 m/s
  noise:
    atmosphere.density_scale:
      process: wiener
      sigma: 0.002
    motor.thrust_scale:
      process: gaussian
      sigma: 0.01
    rocket.aerodynamics.cd_scale:
      half_width: 0.02
      process: uniform
wind:
  direction: 270.0 deg
  profile: constant
  speed: 5.0 m/s
